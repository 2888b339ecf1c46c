# The model as printed: Yan, Weber & Wermter (2013), every equation in its printed form and every value
# of Tables A1-A3. Each value the paper does not give is marked "not given" with its reason, once.
# Sections and fields are MapConfig's (nao_bt/model/config.py); units as there. docs/model.md,
# "Presets: paper and tuned", lists where tuned.yaml departs from this file.

gwr:  # spatial memory, Eqs. 1-12: Table A1
  sigma: 20.0          # [px] Table A1
  eps_b: 0.05          # Table A1 (epsilon_i*)
  eps_n: 0.02          # Table A1
  tau_b: 0.165         # Table A1
  tau_n: 0.066         # Table A1
  mu: 0.09             # Table A1
  h0: 1.0              # Table A1
  age_max: 50          # Table A1 (age_m)
  a_t: 0.7             # Table A1
  h_t: 0.5             # Table A1
  initial_capacity: 64 # not given: preallocated storage only, no effect on what is learned

action:  # action memory, Eqs. 14-20: Table A2
  n_directions: 36     # Section 4.2: 36 action-layer neurons, 10 deg apart
  kappa: 8.0           # Table A2 prints 0, a flat bump (1 / 2 pi) that teaches no direction and contradicts the text's "bump ... around the link orientation" (Eqs. 17-18); 8 (about 50 deg wide) is used in both presets
  eta: 0.2             # Table A2
  uphill_only: false   # Eq. 14 as printed: every connection i1 -> i2 counts
  learn_all_winner_edges: true  # Eq. 20 as printed: all the winner's connections, each its own direction, every sample

dnf:  # action layer, Eqs. 21-26: Table A2
  n: 36                # Section 4.3: 36 neurons
  sigma: 2.0           # [neurons] Table A2
  beta: 1.0            # not given: chosen with c = 0.3 by benchmarks/scan_dnf.py (synthetic inputs; one bump, merging, stronger input wins, no bump at rest)
  c: 0.3               # Table A2's c, read as Eq. 22's inhibition (Table A2 lists Eq. 26's rotation constant separately as c_o)
  g: 3.0               # Table A2
  h: -1.0              # not given: chosen with beta (same scan)
  tau: 2.0             # [steps] not given: chosen with beta (same scan); one Euler step per planning tick
  input_peak: 4.0      # not given: Eq. 14's I has no natural scale (it grows with the active edges), so it is scaled to this peak; chosen with beta (same scan)
  d: 0.3               # [rad] Table A2
  c_o: 0.3             # Table A2
  proportional: false  # Eq. 26 as printed: 0 inside the dead band

obstacle:  # obstacle interaction, Eqs. 35-39: Table A3
  sonar_min: 0.3       # [m] Section 5.1: the sonars are reliable between 30 and 80 cm
  sonar_max: 0.8       # [m] Section 5.1
  a: 1.0               # Table A3
  b: 10.0              # Table A3
  c: 0.5               # Table A3
  gamma: 0.45          # Table A3
  c_o: 0.25            # Table A3
  e: 0.3               # Table A3
  tau_1: 0.3           # [1 per step] Table A3
  tau_2: 0.05          # [1 per step] Table A3
  step_period: 0.5     # [s] not given: the paper adapts "for each step", a Nao walking step (the simulated gait's two steps per second); a tick of dt seconds applies 1 - (1 - tau)^(dt / step_period)
  winner_only: false   # Eq. 37 as printed: argmax over every connection
  view_half_angle: 3.141592653589793  # [rad] Eq. 37 as printed: no restriction to the sonars' view (pi admits every direction)
  release: 0.45        # Eq. 36 as printed: the reflex acts while G < gamma, no hysteresis
  backward_fraction: 0.8  # Section 5.1: backwards under 0.8 gamma
  backward_speed: -0.2 # not given ("slowly backwards"): a fifth of full speed
  recover_up_only: false  # Eqs. 38-39 as printed: c moves towards G either way
  compound: false      # Eq. 38 as printed: the target is G
  min_block_steps: 0.0 # [steps] Eq. 38 as printed: each reading for its own duration
  hold_activation: false  # Eqs. 36-37 as printed: re-evaluated on every reading
  weighted_argmax: false  # Eq. 37 as printed: argmax of s^r q^d
  recover_in_view: false  # Eq. 39 as printed: every connection with an end of s^r > e

planning:  # reward spreading, Eqs. 27-34
  sigma: 20.0          # [px] Eq. 27 with Table A1's sigma
  robot_sigma: 0.0     # [px] Eq. 1 with Table A1's sigma (0: the GWR's sigma)
  temperature: 0.2     # used only by the relative softmax, which is off here
  threshold: 0.0       # not given: under the printed softmax m~_i = e^m_i / sum e^m is about 1 / (number of neurons), so a fixed positive threshold keeps every neuron on a small map and none on a large one; 0 keeps every neuron and lets Eq. 29's e^m_i alone weigh the seeds
  discount: 0.9        # not given (lambda): 0.9^k keeps a usable gradient over 100+ connections
  active_threshold: 0.1  # not given (the group alpha of Eq. 34): s^r > 0.1, within about 2.1 sigma of the robot
  relative_alpha: false  # Eq. 34 with a fixed threshold: alpha is empty far from every neuron
  combine: sum         # Eq. 33 as printed: the seeds' spreads summed
  exclude_alpha: false # Eq. 34 as printed: alpha's own neurons are rated too
  relative_softmax: false  # Eq. 29 as printed: e^m_i / sum e^m_i'
  softmax_next_state: true # Eq. 34 read out by a softmax, as the text after it describes
  next_state_temperature: 1.0  # not given: a plain softmax (temperature 1), as Eq. 29's

appearance:  # appearance memory, Eqs. 13 and 28
  capacity: 64         # [sets] Section 4.1.2: the last 64 views per neuron
  ratio: 0.75          # not given (the paper defers to SURF's matching): Lowe's nearest-neighbour ratio
  min_features: 2      # not given: every view is stored; two descriptors are the fewest the ratio test can use
  max_features_per_set: 64  # not given: perception keeps the 64 strongest keypoints per image, so this keeps every one
  max_descriptors_per_neuron: 4096  # no limit beyond the 64 views of 64 descriptors
  dedup_fraction: 0.5  # used only by dedup, which is off here
  place_radius: 40.0   # [px] used only by the "place" form of Eq. 28, which is off here
  dedup: false         # Eq. 13 as printed: every view is stored, repeats included
  match: pooled        # Eq. 28 as printed: Lowe's test against all of a neuron's features as one set
  match_fraction: false  # Eq. 28 as printed: m_i is the number of matched keypoints

robot_learning:  # learning from the robot's own walking (explore_map): beyond the paper, the same in both presets
  sample_spacing_px: 2.0  # [px] not in the paper: a robot position is learned once the estimate moved this far
  quiet_seconds: 60.0     # [s] not in the paper: tracked time without a new neuron or walked connection that ends learning
  track_cell_px: 20.0     # [px] not in the paper: the cell of the robot's own track (the GWR's sigma)
  track_growth: 0.02      # [1] not in the paper: ... and the track grew by at most this fraction of its cells
  min_neurons: 10         # [neurons] not in the paper: never done with fewer neurons

person_learning:  # when watching the person (learn_map) is done: the paper says "until most of the free space has been visited"
  stop_rule: insertions   # the GWR "grows only when novelty is detected": done once no neuron was inserted for quiet_seconds
  quiet_seconds: 60.0     # [s] not in the paper
  track_cell_px: 20.0     # [px] used only by the track rule, which is off here
  track_growth: 0.02      # [1] used only by the track rule, which is off here
  min_neurons: 10         # [neurons] not in the paper: never done with fewer neurons

view_exploration:  # beyond the paper (it explored by joystick): the same in both presets
  done_rule: views        # drive to the neurons lacking views; done when no untried standpoint would give one a view
  min_views: 1            # [sets] views a neuron needs
  headings: 18            # [1] gaze directions per look-around the standpoint model counts (a view every 20 deg)
