<?xml version="1.0" encoding="UTF-8"?>
<!-- Our engineering version of following, with SteerToPerson (a controller the paper does not have;
     follow_person.xml is the paper's DNF-only following). Follow the walking person for two minutes: the
     target moves and is reset every tick (SetTargetPerson under ReactiveSequence). The robot stands still while close enough (PersonNear: 0.75 m on the floor from
     the ceiling estimates, then until the person is 0.9 m away; or the sonars see the person just ahead
     within 0.8 m): the stop comes before the sonar reflex (0.52-0.63 m from the person's centre), so the
     robot does not back away. Otherwise the reflex first, then SteerToPerson walks straight at the person
     (or at the map node with the most reward, Eqs. 29-33, that is in plain view when the straight line leaves
     the map) at the walk engine's full turn rate, backing out from anything nearer than the person; when it
     cannot (person or robot not tracked, no node in view) NavigateDNF re-plans every tick (Eqs. 27, 34). -->
<root BTCPP_format="4" main_tree_to_execute="FollowPersonSteerTask">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->
  <include path="common.xml"/>
  <include path="learn_map.xml"/>

  <BehaviorTree ID="FollowPersonSteerTask">
    <Sequence name="FollowPersonSteerTask">
      <SubTree ID="EnsureMap"/>
      <Phase label="follow_person_steer"/>
      <SubTree ID="FollowPersonSteer"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="FollowPersonSteer">
    <Trial label="follow_person_steer">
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
              <ReactiveFallback name="ReflexOverFollowing">
                <SonarReflex/>
                <SteerToPerson max_distance_m="8.0" corridor_px="6" backout_speed="1.0" handover_seconds="1.5"/>
                <!-- the shipped-tree rule: every NavigateDNF sits right after a SonarReflex. This one is
                     ticked only on ticks the first found clear (same sonar), so it never fires; adapt off
                     so Eq. 39 does not run twice a tick. -->
                <ReactiveFallback name="ReflexOverNavigation">
                  <SonarReflex adapt="false"/>
                  <NavigateDNF goal_distance="0"/>
                </ReactiveFallback>
              </ReactiveFallback>
            </ReactiveFallback>
          </ReactiveSequence>
        </Timeout>
      </ForceSuccess>
    </Trial>
  </BehaviorTree>

</root>
