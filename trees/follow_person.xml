<?xml version="1.0" encoding="UTF-8"?>
<!-- Follow the walking person (Section 6.2, the paper's following): the person's position is the target,
     set again on every tick (SetTargetPerson under ReactiveSequence), so the reward spreads from where the
     person is now and NavigateDNF re-plans on every tick (Eqs. 27, 29-34, 14, 21-26); the sonar reflex
     (Eqs. 35-39) pre-empts it. When the robot is close the navigation is achieved and it stands still
     (PersonNear: 0.75 m on the floor from the ceiling estimates, then until the person is 0.9 m away; or the
     sonars see the person just ahead within 0.8 m), before the reflex would back it away from the person
     (0.52-0.63 m from the person's centre). No other controller: follow_person_steer.xml is our engineering
     version with SteerToPerson. -->
<root BTCPP_format="4" main_tree_to_execute="FollowPersonTask">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->
  <include path="common.xml"/>
  <include path="learn_map.xml"/>

  <BehaviorTree ID="FollowPersonTask">
    <Sequence name="FollowPersonTask">
      <SubTree ID="EnsureMap"/>
      <Phase label="follow_person"/>
      <SubTree ID="FollowPerson"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="FollowPerson">
    <Trial label="follow_person">
      <ForceSuccess>
        <Timeout msec="120000">
          <ReactiveSequence name="Replan">
            <SetTargetPerson min_confidence="0.2" hold_seconds="5"/>
            <ReactiveFallback name="KeepClose">
              <ReactiveSequence name="CloseEnough">
                <ReactiveFallback name="Near">
                  <PersonNear stop_m="0.75" resume_m="0.9"/>
                  <TargetInSonarRange sonar_m="0.47" max_distance_m="0.8"/>
                </ReactiveFallback>
                <StandStill/>
              </ReactiveSequence>
              <SubTree ID="SafeNavigation" goal_px="0"/>
            </ReactiveFallback>
          </ReactiveSequence>
        </Timeout>
      </ForceSuccess>
    </Trial>
  </BehaviorTree>

</root>
