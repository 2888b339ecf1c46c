<?xml version="1.0" encoding="UTF-8"?>
<!-- Follow the walking person for two minutes: the target moves, the robot re-plans every tick
     (SetTargetPerson and NavigateDNF run on every tick under ReactiveSequence), stands still while
     close enough (0.75 m on the floor from the ceiling estimate, or the sonars see the person just
     ahead within 0.8 m) and walks again when the person moves away. The stop comes before the
     sonar reflex (0.52-0.63 m from the person's centre), so the robot does not back away. -->
<root BTCPP_format="4" main_tree_to_execute="FollowPersonTask">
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
                  <GoalReached distance_m="0.75"/>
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
