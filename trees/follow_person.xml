<?xml version="1.0" encoding="UTF-8"?>
<!-- Follow the walking person for two minutes: the target moves, the robot re-plans every tick,
     stands still while close enough (0.9 m on the floor, or the sonars see the person just ahead)
     and walks again when the person moves away. -->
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
                  <GoalReached distance_m="0.9"/>
                  <TargetInSonarRange sonar_m="0.47" max_distance_m="1.0"/>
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
