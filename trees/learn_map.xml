<?xml version="1.0" encoding="UTF-8"?>
<!-- Learn the sensorimotor map by watching the person walk, until the map stops growing (Section 6.1). -->
<root BTCPP_format="4" main_tree_to_execute="LearnMap">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->

  <BehaviorTree ID="LearnMap">
    <Sequence name="LearnMap">
      <Phase label="learn_map"/>
      <!-- when the map has stopped growing is the model's decision (MapConfig.person_learning) -->
      <ObservePerson min_confidence="0.5" max_seconds="900"/>
    </Sequence>
  </BehaviorTree>

  <!-- Learn only when the blackboard has no usable map yet (e.g. none was given with __map). -->
  <BehaviorTree ID="EnsureMap">
    <Fallback name="EnsureMap">
      <HaveMap min_neurons="10"/>
      <SubTree ID="LearnMap"/>
    </Fallback>
  </BehaviorTree>

</root>
