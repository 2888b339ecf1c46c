# The tuned model: MapConfig's defaults (what every run used before the presets), for the simulated Nao and
# its 320 x 240 fish-eye ceiling camera. Fields equal to paper.yaml are the paper's values (or the values
# paper.yaml states for what the paper does not give); every field that differs has its one-line reason
# under "reasons" at the end (checked by the loader; docs/model.md "Presets: paper and tuned" tabulates them).

gwr:
  sigma: 20.0
  eps_b: 0.05
  eps_n: 0.02
  tau_b: 0.165
  tau_n: 0.066
  mu: 0.09
  h0: 1.0
  age_max: 50
  a_t: 0.7
  h_t: 0.5
  initial_capacity: 64

action:
  n_directions: 36
  kappa: 8.0
  eta: 0.2
  uphill_only: true
  learn_all_winner_edges: false

dnf:
  n: 36
  sigma: 2.0
  beta: 6.0
  c: 4.0
  g: 3.0
  h: -2.0
  tau: 3.0
  input_peak: 8.0
  d: 0.3
  c_o: 0.3
  proportional: true

obstacle:
  sonar_min: 0.3
  sonar_max: 0.8
  a: 1.0
  b: 10.0
  c: 0.5
  gamma: 0.45
  c_o: 0.25
  e: 0.3
  tau_1: 0.8
  tau_2: 0.003
  step_period: 0.5
  winner_only: false
  view_half_angle: 1.0
  release: 0.8
  backward_fraction: 0.8
  backward_speed: -0.2
  recover_up_only: true
  compound: true
  min_block_steps: 1.0
  hold_activation: true
  weighted_argmax: true
  recover_in_view: true

planning:
  sigma: 20.0
  robot_sigma: 12.0
  temperature: 0.2
  threshold: 0.1
  discount: 0.9
  active_threshold: 0.1
  relative_alpha: true
  combine: max
  exclude_alpha: false
  relative_softmax: true
  softmax_next_state: false
  next_state_temperature: 1.0

appearance:
  capacity: 64
  ratio: 0.75
  min_features: 5
  max_features_per_set: 64
  max_descriptors_per_neuron: 640
  dedup_fraction: 0.5
  place_radius: 40.0
  dedup: true
  match: place
  match_fraction: true

# One line per field that differs from paper.yaml: why tuned departs (not part of MapConfig).

robot_learning:  # learning from the robot's own walking (beyond the paper): as paper.yaml
  sample_spacing_px: 2.0  # [px]
  quiet_seconds: 60.0     # [s]
  track_cell_px: 20.0     # [px]
  track_growth: 0.02      # [1]
  min_neurons: 10         # [neurons]

person_learning:  # when watching the person (learn_map) is done
  stop_rule: visited      # the person's track no longer reaches new cells (docs/map_learning.md)
  quiet_seconds: 60.0     # [s]
  track_cell_px: 20.0     # [px]
  track_growth: 0.02      # [1]
  min_neurons: 10         # [neurons]

view_exploration:  # as paper.yaml
  done_rule: views        # drive to the neurons lacking views; done when no untried standpoint would give one a view
  min_views: 1            # [sets] views a neuron needs
  headings: 18            # [1] gaze directions per look-around the standpoint model counts (a view every 20 deg)

reasons:
  person_learning.stop_rule: "the paper stops \"until most of the free space has been visited\": the person's track stopped growing in 9 of 9 runs (3 worlds x 3 seeds) at 203-385 s with 100 % coverage; no insertion for 60 s (insertions) came in 6 of 9 within 360-420 s (docs/map_learning.md)"
  action.uphill_only: "with lambda = 0.9 the printed sum lets sideways and backward transitions feed the action layer almost as strongly as those towards the goal: point robot 11/30 printed, 25/30 gated (lambda 0.3: 27/30, 28/30)"
  action.learn_all_winner_edges: "our reading of 'a connection is active' as the one the person just walked; no gain measured (point robot 25/30 against 29/30 printed), kept as the runs' setting"
  dnf.beta: "strong excitation with strong inhibition (beta 6, c 4) also picks one of two equal opposite inputs, which no scanned setting with c = 0.3 does"
  dnf.c: "global inhibition 4: with the input at a peak of 8 it selects one of two equal opposite inputs and still lets a bump move 90 deg in 10 steps"
  dnf.h: "resting level -2 with beta 6 and c 4: in the middle of the region that passes all six DNF criteria (docs/model.md, Action layer)"
  dnf.tau: "3 steps with beta 6 and c 4: in the middle of the region that passes all six DNF criteria"
  dnf.input_peak: "8 with beta 6 and c 4: a large input with strong inhibition gives both selection and a bump that follows its input"
  dnf.proportional: "with the on/off Eq. 26 the robot walks with heading errors up to d = 17 deg (median 16 deg measured) and drifts up to 0.3 m per metre"
  obstacle.tau_1: "0.8 per step: one step against an obstacle takes c 80 % of the way to G (alone it matters little: five 1.5 s block / 4 s clear rounds leave 0.05 with 0.3, 0.03 with 0.8)"
  obstacle.tau_2: "0.003 per step (about 6 min from 0 to 0.9): at Table A3's 0.05 ten clear seconds bring a blocked connection from 0 to 0.64 and five block/clear rounds leave it at 0.37"
  obstacle.view_half_angle: "the printed argmax also lowered connections of the way round the obstacle (s^r wider than the neuron spacing, q^d largest near the goal)"
  obstacle.release: "released at gamma the robot hovered at the threshold, reflex and navigation alternating every tick (75-120 s at the tea table)"
  obstacle.recover_up_only: "as printed, beside furniture (gamma < G < 1 for minutes) Eq. 39 lowered every connection round the robot alike, the free way included"
  obstacle.compound: "with G about 0.4 at firing a weight never fell under 0.4 however often the robot was blocked there, not enough for a detour of 10+ connections"
  obstacle.min_block_steps: "the reflex fires for 1-2 ticks; scaled per 0.1 s tick an activation took a fresh weight only to 0.83"
  obstacle.hold_activation: "re-evaluated each tick, Eq. 37 moved to the next-best connection (the lowered weight) and followed the robot's own turn"
  obstacle.weighted_argmax: "as printed the argmax ignores c: at the sofa's end (home test 1) one connection already at 0 was lowered 110 times in a trial while the others into the same neuron kept the heading into the gap for 120 s"
  obstacle.recover_in_view: "a robot turning on the spot beside a blocked gap recovered the gap's connections while facing the free side as fast as the reflex lowered them facing the gap (flat test 1: 0.27 -> 0.39 between trials)"
  planning.robot_sigma: "20 px is 0.48 m in this ceiling camera (0.18 m in the paper's): a neuron on a chair 0.56 m away pulled the robot under the dining table"
  planning.relative_alpha: "with s^r of width 12 px a robot more than 26 px (about 0.6 m) from every neuron had an empty alpha, q^d = 0 and no heading and stood still for the rest of its trial (2 of 18 go_to_person failures on flat and loft); relative: 49/80 against 46/80 over four worlds, no such stop left"
  planning.threshold: "with the relative softmax (T = 0.2) the seeds are the neurons matching at least 54 % as well as the best"
  planning.combine: "the sum needs one Dijkstra per seed (about 0.5 s at 10,000 neurons); the max has the same seeds, decay and direction of ascent"
  planning.relative_softmax: "the printed softmax gives every neuron about 1/n on large maps, so no fixed threshold can tell the target from the rest"
  planning.softmax_next_state: "a softmax at temperature 1 over q^d in [0, 1] gives every rated neuron, rewarded or not, between e^-1 and 1 of the best share, flattening the direction"
  appearance.min_features: "a handful of descriptors matches almost anything"
  appearance.max_descriptors_per_neuron: "ten views per neuron keep matching a 300-neuron map near 50 ms (64 views: about 0.7 s for SIFT)"
  appearance.dedup: "a robot lingering at a neuron fills its 64 slots with copies of one view within seconds"
  appearance.match: "by chance 10-25 % of a query's keypoints pass the ratio test against any view (floor, sofa, walls); object search 65 % with places vs 51 % per set"
  appearance.match_fraction: "m in [0, 1] like Eq. 27's person match; with the relative softmax the seeds do not depend on this scale"
