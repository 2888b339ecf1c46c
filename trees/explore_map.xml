<?xml version="1.0" encoding="UTF-8"?>
<!-- Learn the sensorimotor map from the robot's own walking (beyond the paper: its future work). The robot
     wanders towards floor its map does not know yet (Wander), the sonar reflex turning it away from
     obstacles; meanwhile ObserveRobot feeds the ceiling tracker's estimate of the robot's own position to
     the map (GWR, Eqs. 1-12; action learning on the robot's transitions, Eqs. 15-20), until the map stops
     growing (MapConfig.robot_learning: no neuron inserted for 60 s of tracked walking and the robot's own
     track no longer growing) or the time budget runs out. A map already on the blackboard (e.g. a person's
     map given with __map) is refined, not replaced. -->
<root BTCPP_format="4" main_tree_to_execute="ExploreMap">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->

  <BehaviorTree ID="ExploreMap">
    <Sequence name="ExploreMap">
      <Phase label="explore_map"/>
      <Parallel name="WalkAndLearn" success_count="1" failure_count="1">
        <ObserveRobot min_confidence="0.5" max_seconds="900"/>
        <ReactiveFallback name="ReflexOverWander">
          <SonarReflex adapt="false"/>
          <Wander speed="1.0" lookahead_m="3.0" clearance_m="0.25" decide_seconds="8"/>
        </ReactiveFallback>
      </Parallel>
    </Sequence>
  </BehaviorTree>

</root>
