<?xml version="1.0" encoding="UTF-8"?>
<!-- Building blocks shared by the task trees (included with <include path="common.xml"/>). -->
<root BTCPP_format="4">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->

  <!-- The reactive arbitration: the sonar reflex is evaluated first on every tick; on the tick it
       fires, the ReactiveFallback stops (terminates) the running navigation; once the way is
       clear the reflex fails and navigation starts again from a DNF at rest.
       goal_px: NavigateDNF's success radius (0 = never succeed, for following). -->
  <BehaviorTree ID="SafeNavigation">
    <ReactiveFallback name="ReflexOverNavigation">
      <SonarReflex/>
      <NavigateDNF goal_distance="{goal_px}"/>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- Walk to /nao/target until the robot is within goal_px of it (checked first on every tick,
       so the robot does not back away from a goal that the sonar sees as an obstacle). -->
  <BehaviorTree ID="Approach">
    <ReactiveFallback name="Approach">
      <GoalReached distance_px="{goal_px}"/>
      <SubTree ID="SafeNavigation" goal_px="{goal_px}"/>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- Walk to the person (/nao/target) until the robot is within goal_m metres of them on the floor
       (GoalReached through the ceiling calibration), or until the sonars see the person just ahead
       (TargetInSonarRange: the ceiling estimate of a person near the fish-eye's edge can be
       0.1-0.2 m off, the sonar is not). Both are checked first on every tick: the person's legs are
       a sonar obstacle and the reflex fires at 0.52-0.63 m from the person's centre, so the robot
       must stop before that or it backs away from its goal. -->
  <BehaviorTree ID="ApproachPerson">
    <ReactiveFallback name="ApproachPerson">
      <GoalReached distance_m="{goal_m}"/>
      <TargetInSonarRange sonar_m="0.47" max_distance_m="0.8"/>
      <SubTree ID="SafeNavigation" goal_px="0"/>
    </ReactiveFallback>
  </BehaviorTree>

</root>
