<?xml version="1.0" encoding="UTF-8"?>
<!-- Building blocks shared by the task trees (included with <include path="common.xml"/>). -->
<root BTCPP_format="4">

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

</root>
