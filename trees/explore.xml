<?xml version="1.0" encoding="UTF-8"?>
<!-- Walk to the map neurons that have no appearance yet, nearest first, storing head-camera views
     at the robot's neuron on the way (Eq. 13); stop when 90 % of the neurons have a view. -->
<root BTCPP_format="4" main_tree_to_execute="Explore">
  <include path="common.xml"/>
  <include path="learn_map.xml"/>

  <BehaviorTree ID="Explore">
    <Sequence name="Explore">
      <SubTree ID="EnsureMap"/>
      <Phase label="explore"/>
      <ForceSuccess>
        <Timeout msec="900000">
          <Parallel name="WalkAndLook" success_count="1" failure_count="1">
            <LearnAppearance min_confidence="0.3"/>
            <ForceSuccess name="UntilCovered">
              <KeepRunningUntilFailure>
                <Sequence name="VisitNext">
                  <Explore coverage="0.9"/>
                  <ForceSuccess>
                    <Timeout msec="60000">
                      <SubTree ID="Approach" goal_px="25"/>
                    </Timeout>
                  </ForceSuccess>
                </Sequence>
              </KeepRunningUntilFailure>
            </ForceSuccess>
          </Parallel>
        </Timeout>
      </ForceSuccess>
    </Sequence>
  </BehaviorTree>

</root>
