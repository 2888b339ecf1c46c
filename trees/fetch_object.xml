<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's demonstration video: find the object shown in /nao/query, pick it up, carry it to
     the person and put it down. The map brings the robot to the target node (within about 0.7 m of
     the object); the head camera takes it the rest of the way: ApproachSeenObject turns until the
     query's keypoints are in view, walks at them and closes in once the sonar sees the support
     just ahead. A failed grasp tries the approach once more (closing in again). -->
<root BTCPP_format="4" main_tree_to_execute="FetchObjectTask">
  <include path="common.xml"/>
  <include path="explore.xml"/>
  <include path="find_object.xml"/>
  <include path="go_to_person.xml"/>

  <BehaviorTree ID="FetchObjectTask">
    <Sequence name="FetchObjectTask">
      <SubTree ID="Explore"/>
      <Phase label="fetch_object"/>
      <SubTree ID="FetchObject"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="FetchObject">
    <Sequence name="FetchObject">
      <!-- the walk to the target node may end short of it (the reflex keeps the robot off the
           furniture the object stands on): the head camera takes over from wherever it ends -->
      <ForceSuccess>
        <SubTree ID="FindObject"/>
      </ForceSuccess>
      <SubTree ID="ReachAndGrasp"/>
      <SubTree ID="GoToPerson"/>
      <PutDown seconds="5"/>
    </Sequence>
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
