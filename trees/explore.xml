<?xml version="1.0" encoding="UTF-8"?>
<!-- Learn what the room looks like (Eq. 13): look around on the spot (one whole turn), walk to the
     nearest part of the map not seen from close by yet (viewpoints about 55 px = 1.3 m apart, nearest
     along the map's connections), look around again, until every neuron was seen (MapConfig.view_exploration
     done_rule "seen"), or, with "views" (the default), at standpoints chosen for the neurons lacking a view
     until no untried standpoint would give one a view. Meanwhile
     LearnAppearance stores a head-camera view every 20 deg of turn or 0.25 m of walk at the neuron the
     robot looks at, 40 px ahead (assign="robot" is the paper's: at the robot's own neuron). -->
<root BTCPP_format="4" main_tree_to_execute="ExploreForViews">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->
  <include path="common.xml"/>
  <include path="learn_map.xml"/>

  <BehaviorTree ID="ExploreForViews">
    <Sequence name="Explore">
      <SubTree ID="EnsureMap"/>
      <Phase label="explore"/>
      <ForceSuccess>
        <Timeout msec="900000">
          <Parallel name="WalkAndLook" success_count="1" failure_count="1">
            <LearnAppearance min_confidence="0.3" assign="gaze" gaze_px="40" min_turn_deg="20" min_move_m="0.25"/>
            <Sequence name="Tour">
              <LookAround angle_deg="360" turn="1.0"/>
              <ForceSuccess name="UntilSeen">
                <KeepRunningUntilFailure>
                  <Sequence name="NextViewpoint">
                    <!-- which viewpoints, and when all is seen, is the model's view_exploration.done_rule: with "views"
                         standpoints for the neurons lacking views, gaze_px as LearnAppearance's -->
                    <Explore spacing_px="50" coverage="1.0" metric="path" order="tour" gaze_px="40"/>
                    <!-- a viewpoint not reached in 60 s is given up: turn away from what blocked the walk -->
                    <Fallback name="GoAndLookOrTurnAway">
                      <Sequence name="GoAndLook">
                        <Timeout msec="60000">
                          <SubTree ID="Approach" goal_px="15"/>
                        </Timeout>
                        <LookAround angle_deg="360" turn="1.0"/>
                      </Sequence>
                      <LookAround name="TurnAway" angle_deg="180" turn="1.0"/>
                    </Fallback>
                  </Sequence>
                </KeepRunningUntilFailure>
              </ForceSuccess>
            </Sequence>
          </Parallel>
        </Timeout>
      </ForceSuccess>
    </Sequence>
  </BehaviorTree>

</root>
