<?xml version="1.0" encoding="UTF-8"?>
<!-- Find an object from a picture of it (Section 6.3): the appearance memory gives the target node
     (Eq. 28) and the robot walks there. The query is /nao/query (the run loop puts the features of
     __query-image there); FindAllObjects takes the queries of /nao/queries one after another. -->
<root BTCPP_format="4" main_tree_to_execute="FindObjectTask">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->
  <include path="common.xml"/>
  <include path="explore.xml"/>

  <BehaviorTree ID="FindObjectTask">
    <Sequence name="FindObjectTask">
      <SubTree ID="ExploreForViews"/>
      <Phase label="find_object"/>
      <SubTree ID="FindObject"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="FindObject">
    <Trial label="find_object">
      <Timeout msec="180000">
        <Sequence name="LocateAndApproach">
          <SetTargetObject features="{query}"/>
          <SubTree ID="Approach" goal_px="30"/>
        </Sequence>
      </Timeout>
    </Trial>
  </BehaviorTree>

  <BehaviorTree ID="FindAllObjects">
    <ForceSuccess name="UntilNoQueryLeft">
      <KeepRunningUntilFailure>
        <Sequence name="NextObject">
          <NextQuery/>
          <ForceSuccess>
            <SubTree ID="FindObject"/>
          </ForceSuccess>
        </Sequence>
      </KeepRunningUntilFailure>
    </ForceSuccess>
  </BehaviorTree>

</root>
