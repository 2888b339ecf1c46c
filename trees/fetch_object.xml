<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's demonstration video: find the object shown in /nao/query, pick it up, carry it to
     the person and put it down. -->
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
      <SubTree ID="FindObject"/>
      <PickUp object="{query}" seconds="5"/>
      <SubTree ID="GoToPerson"/>
      <PutDown seconds="5"/>
    </Sequence>
  </BehaviorTree>

</root>
