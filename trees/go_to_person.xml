<?xml version="1.0" encoding="UTF-8"?>
<!-- Navigate to the person (Section 6.2): the person target is refreshed every tick. -->
<root BTCPP_format="4" main_tree_to_execute="GoToPersonTask">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->
  <include path="common.xml"/>
  <include path="learn_map.xml"/>

  <BehaviorTree ID="GoToPersonTask">
    <Sequence name="GoToPersonTask">
      <SubTree ID="EnsureMap"/>
      <Phase label="go_to_person"/>
      <SubTree ID="GoToPerson"/>
    </Sequence>
  </BehaviorTree>

  <!-- One trial: fails after 120 s of simulated time. The robot first waits (standing, at most
       10 s) until the tracker sees the person, then tracks and approaches. When the tracker loses
       the person for more than 2 s (or navigation fails), it stops and starts over (waits for the
       person again) until the timeout: a tracker that loses the person just after they were moved
       must not end the trial. -->
  <BehaviorTree ID="GoToPerson">
    <Trial label="go_to_person">
      <Timeout msec="120000">
        <RetryUntilSuccessful num_attempts="50">
          <Sequence name="FindAndApproach">
            <RetryUntilSuccessful num_attempts="100">
              <SetTargetPerson min_confidence="0.2" hold_seconds="2"/>
            </RetryUntilSuccessful>
            <ReactiveSequence name="TrackAndApproach">
              <SetTargetPerson min_confidence="0.2" hold_seconds="2"/>
              <SubTree ID="ApproachPerson" goal_m="0.6"/>
            </ReactiveSequence>
          </Sequence>
        </RetryUntilSuccessful>
      </Timeout>
    </Trial>
  </BehaviorTree>

  <!-- Repeated trials from start poses the run loop chooses (RequestPlacement start="random"). -->
  <BehaviorTree ID="GoToPersonTrials">
    <Repeat num_cycles="{trials}">
      <Sequence name="OneTrial">
        <RequestPlacement start="random" label="go_to_person"/>
        <ForceSuccess>
          <SubTree ID="GoToPerson"/>
        </ForceSuccess>
      </Sequence>
    </Repeat>
  </BehaviorTree>

</root>
