<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's experiments in order (Section 6): learn the map by watching the person (6.1),
     explore to learn the room's appearance, navigate to the person from random starts (6.2), find
     each object from a photo of it (6.3), and repeat the narrow-path trial from the same start
     while the map adapts (6.4). Each phase after learning may fail without stopping the protocol. -->
<root BTCPP_format="4" main_tree_to_execute="Protocol">
  <include path="nodes_model.xml"/>  <!-- the node palette, for Groot2 -->
  <include path="common.xml"/>
  <include path="learn_map.xml"/>
  <include path="explore.xml"/>
  <include path="go_to_person.xml"/>
  <include path="find_object.xml"/>

  <BehaviorTree ID="Protocol">
    <Sequence name="Protocol">
      <SubTree ID="EnsureMap"/>
      <ForceSuccess>
        <SubTree ID="ExploreForViews"/>
      </ForceSuccess>
      <Phase label="go_to_person"/>
      <SubTree ID="GoToPersonTrials" trials="20"/>
      <Phase label="find_object"/>
      <SubTree ID="FindAllObjects"/>
      <Phase label="narrow_path"/>
      <SubTree ID="NarrowPathTrials" trials="4"/>
    </Sequence>
  </BehaviorTree>

  <!-- Figure 7: every trial starts from the same pose, the person waits behind the narrow
       passage; the reflex lowers the blocked connection until the plan takes the other way. -->
  <BehaviorTree ID="NarrowPathTrials">
    <Repeat num_cycles="{trials}">
      <Sequence name="OneNarrowTrial">
        <RequestPlacement start="narrow" label="narrow_path"/>
        <ForceSuccess>
          <Trial label="narrow_path">
            <Timeout msec="180000">
              <ReactiveSequence name="TrackAndApproach">
                <SetTargetPerson min_confidence="0.2" hold_seconds="2"/>
                <SubTree ID="ApproachPerson" goal_m="0.6"/>
              </ReactiveSequence>
            </Timeout>
          </Trial>
        </ForceSuccess>
      </Sequence>
    </Repeat>
  </BehaviorTree>

</root>
