<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's demonstration video: find the object shown in /nao/query, pick it up, carry it to
     the person and put it down. The map brings the robot near the target node (Eq. 28; within about
     1 m); the head camera takes it the rest of the way: ApproachSeenObject turns until the
     query's keypoints are in view, walks at them and closes in once the sonar sees the support
     just ahead. A failed grasp tries the approach once more (closing in again). -->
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
      <!-- the walk to the target node may end short of it (the reflex keeps the robot off the
           furniture the object stands on); within 60 px (about 1.4 m) the head camera takes over -->
      <ForceSuccess>
        <SubTree ID="NearObject"/>
      </ForceSuccess>
      <GoalReached name="NearEnoughToLook" distance_px="60"/>
      <SubTree ID="ReachAndGrasp"/>
      <SubTree ID="GoToPerson"/>
      <PutDown seconds="5"/>
    </Sequence>
  </BehaviorTree>

  <!-- FindObject's walk with a looser goal: within 40 px (about 1 m) of the target node the object
       is in the head camera's reach; at most 120 s. -->
  <BehaviorTree ID="NearObject">
    <Trial label="find_object">
      <Timeout msec="120000">
        <Sequence name="LocateAndApproach">
          <SetTargetObject features="{query}"/>
          <SubTree ID="Approach" goal_px="40"/>
        </Sequence>
      </Timeout>
    </Trial>
  </BehaviorTree>

  <BehaviorTree ID="ReachAndGrasp">
    <Trial label="grasp">
      <RetryUntilSuccessful num_attempts="2">
        <Sequence name="ApproachAndGrasp">
          <Timeout msec="60000">
            <ApproachSeenObject features="{query}"/>
          </Timeout>
          <PickUp object="{query}" seconds="2"/>
        </Sequence>
      </RetryUntilSuccessful>
    </Trial>
  </BehaviorTree>

</root>
