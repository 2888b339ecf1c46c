<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's demonstration video: find the object shown in /nao/query, pick it up, carry it to
     the person and put it down. The map brings the robot near the target node (Eq. 28); the head
     camera finds the object there, its bearings and the target node give its position, and the
     robot walks to the map's free floor nearest to it (the side of its support nearest to it),
     then up to it as the head camera sees it, and asks for the grasp. A missed grasp: back off
     and try the next approach point (three attempts); no sighting at the target node: the next
     best target node (three in all). -->
<root BTCPP_format="4" main_tree_to_execute="FetchObjectTask">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->
  <include path="common.xml"/>
  <include path="explore.xml"/>
  <include path="go_to_person.xml"/>

  <BehaviorTree ID="FetchObjectTask">
    <Sequence name="FetchObjectTask">
      <SubTree ID="ExploreForViews"/>
      <Phase label="fetch_object"/>
      <SubTree ID="FetchObject"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="FetchObject">
    <Sequence name="FetchObject">
      <!-- a target node where the head camera does not find the object is left out the next time -->
      <RetryUntilSuccessful name="FindAndGrasp" num_attempts="3">
        <Sequence name="FindAndGraspOnce">
          <ForceSuccess>
            <SubTree ID="NearObject"/>
          </ForceSuccess>
          <SubTree ID="ReachAndGrasp"/>
        </Sequence>
      </RetryUntilSuccessful>
      <SubTree ID="GoToPerson"/>
      <PutDown seconds="5"/>
    </Sequence>
  </BehaviorTree>

  <!-- FindObject's walk with a looser goal: within 40 px (about 1 m) of the target node, or as soon
       as the head camera sees the object within 2.5 m (WatchObject); at most 120 s, and it gives up
       once it has got no nearer for 30 s (Progressing: the reflex and the navigation holding it in
       one place), so the approach points round the target node are tried instead. -->
  <BehaviorTree ID="NearObject">
    <Trial label="find_object">
      <Timeout msec="120000">
        <Sequence name="LocateAndApproach">
          <SetTargetObject features="{query}" skip_missed="true"/>
          <ReactiveSequence name="WalkWhileProgressing">
            <Progressing/>
            <ReactiveFallback name="WalkWatching">
              <GoalReached distance_px="40"/>
              <WatchObject features="{query}" max_distance_m="2.5" look_period_s="0.5"/>
              <SubTree ID="SafeNavigation" goal_px="40"/>
            </ReactiveFallback>
          </ReactiveSequence>
        </Sequence>
      </Timeout>
    </Trial>
  </BehaviorTree>

  <!-- Up to three attempts: choose where to stand (LocateObject: first straight at the object if
       it was just seen, else the map's free floor nearest to where it was seen, the side of its
       support nearest to it; never seen: round the target node), walk there (at most 45 s),
       walk up to it as the head camera sees it, ask for the grasp (PickUp refuses unless the
       object was seen in the last 8 s within 35 deg of straight ahead). After a miss: back off 3 s and try the next approach point. -->
  <BehaviorTree ID="ReachAndGrasp">
    <Trial label="grasp">
      <RetryUntilSuccessful num_attempts="3">
        <Fallback name="GraspOrBackOff">
          <Sequence name="ApproachAndGrasp">
            <LocateObject features="{query}"/>
            <ForceSuccess>
              <Timeout msec="45000">
                <ReactiveSequence name="WalkToApproachPointWhileProgressing">
                  <Progressing/>
                  <ReactiveFallback name="WalkToApproachPoint">
                    <GoalReached distance_px="10"/>
                    <SubTree ID="SafeNavigation" goal_px="10"/>
                  </ReactiveFallback>
                </ReactiveSequence>
              </Timeout>
            </ForceSuccess>
            <Timeout msec="60000">
              <ApproachSeenObject features="{query}"/>
            </Timeout>
            <PickUp object="{query}" seconds="2"/>
          </Sequence>
          <Sequence name="Recover">
            <BackOff seconds="3"/>
            <AlwaysFailure/>
          </Sequence>
        </Fallback>
      </RetryUntilSuccessful>
    </Trial>
  </BehaviorTree>

</root>
