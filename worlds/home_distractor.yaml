# worlds/home.yaml with the second-person distractor switched on (person.distractor); everything else
# is a copy of home.yaml (tests/test_config.py checks that the two differ only there).
# A home-like laboratory of 5 x 6 m after the paper's Figure 4B: a living area in the north half
# (sofa, tea table 25 cm in front of it, armchair, side table, plant), a dining corner in the south
# (table with four chairs), a low bookcase on the west wall, a picture on the east wall and the
# Nao's docking station by the east wall. World frame: x east, y north, metres; angles in degrees.
# Every field is documented in worlds/README.md.
name: home_distractor
seed: 0

room:
  width: 5.0            # along x [m]
  depth: 6.0            # along y [m]
  wall_height: 2.0      # [m]
  wall_thickness: 0.1   # [m]
  floor_colour: [1.0, 1.0, 1.0]
  floor_texture: textures/floor_wood.png
  wall_colour: [0.88, 0.86, 0.8]
  wall_texture: null    # plain walls: cheaper to render, and a repeated print only confuses matching
  texture_tile: 1.0     # textures repeat every metre

furniture:
  # Living area. The sofa's back is against the north wall; it faces south (-y).
  - {name: sofa, kind: sofa, position: [-0.6, 2.5], yaw: 0, size: [2.0, 0.85, 0.8],
     colour: [1.0, 1.0, 1.0], texture: textures/fabric.png}
  # Tea table: its north edge (y = 1.825) is 25 cm from the sofa's front (y = 2.075).
  - {name: tea_table, kind: box, position: [-0.6, 1.575], yaw: 0, size: [1.0, 0.5, 0.42],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  # Armchair east of the tea table, its back to the east, facing west (yaw -90).
  - {name: armchair, kind: armchair, position: [1.5, 1.6], yaw: -90, size: [0.85, 0.85, 0.8],
     colour: [1.0, 0.85, 0.75], texture: textures/fabric.png}
  - {name: side_table, kind: cylinder, position: [1.55, 2.55], yaw: 0, size: [0.45, 0.45, 0.5],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  # Low bookcase on the west wall, its back to the wall (yaw 90: back on -x), facing east.
  - {name: bookcase, kind: shelf, position: [-2.3, 0.2], yaw: 90, size: [1.4, 0.4, 0.9],
     colour: [1.0, 1.0, 1.0], texture: textures/book_spines.png}
  # Dining corner: a 1.4 x 0.8 m table, two chairs on each long side facing it.
  - {name: dining_table, kind: table, position: [0.3, -1.8], yaw: 0, size: [1.4, 0.8, 0.75],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  - {name: chair_nw, kind: chair, position: [-0.05, -1.15], yaw: 0, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  - {name: chair_ne, kind: chair, position: [0.65, -1.15], yaw: 0, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  - {name: chair_sw, kind: chair, position: [-0.05, -2.45], yaw: 180, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  - {name: chair_se, kind: chair, position: [0.65, -2.45], yaw: 180, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}

objects:
  # The paper's examples (book, bottle, docking station) and three more. Each object's `candidates` are the
  # other places an object-finding experiment may put it (the paper: "placed in different positions each
  # time"); the first experiment keeps `position`. No placement of one object comes near one of another's.
  - {name: book, shape: box, size: [0.17, 0.04, 0.24], support: tea_table, position: [-0.85, 1.5], yaw: 0,
     texture: textures/book_cover.png, graspable: true,
     candidates: [{support: dining_table, position: [-0.15, -1.75]}, {support: bookcase, position: [-2.3, 0.65], yaw: -90},
                  {support: chair_sw, position: [-0.05, -2.4]}]}
  - {name: bottle, shape: cylinder, size: [0.08, 0.08, 0.26], support: tea_table, position: [-0.3, 1.5],
     texture: textures/bottle_label.png, graspable: true,
     candidates: [{support: dining_table, position: [0.75, -1.75]}, {support: bookcase, position: [-2.3, -0.3]},
                  {support: armchair, position: [1.45, 1.6]}]}
  - {name: cup, shape: cylinder, size: [0.09, 0.09, 0.11], support: side_table, position: [1.55, 2.55],
     texture: textures/cup_pattern.png, graspable: true,
     candidates: [{support: tea_table, position: [-0.6, 1.6]}, {support: dining_table, position: [0.3, -1.75]}]}
  - {name: plant, shape: cylinder, size: [0.4, 0.4, 0.7], support: floor, position: [2.2, 2.7],
     texture: textures/plant_leaves.png,
     candidates: [[-2.2, 2.7], [2.2, -2.7], [-2.2, -2.4]]}
  # A picture hung low (centre 0.75 m) so that the Nao's head camera (0.52 m) sees it.
  - {name: picture, shape: box, size: [0.6, 0.03, 0.45], support: wall, position: [2.5, 0.3, 0.75],
     texture: textures/painting.png,
     candidates: [[-2.5, -1.5, 0.75], [-1.0, -3.0, 0.75], [1.2, 3.0, 0.75]]}
  - {name: docking_station, shape: box, size: [0.4, 0.35, 0.15], support: floor, position: [2.25, -1.2], yaw: 90,
     texture: textures/dock_panel.png,
     candidates: [{position: [-2.25, -0.9], yaw: 90}, {position: [1.35, -2.75], yaw: 180}]}

cameras:
  ceiling:
    model: fisheye      # equidistant fish-eye like the paper's camera (or pinhole)
    height: 2.7         # above the room centre [m]
    fov_deg: null       # null: the widest view that still shows the whole floor, with the margin:
    margin: 0.2         # 20 % of the half-image left around the floor so that what stands near a wall stays
                        # in view: the robot's head (0.57 m) everywhere, the person's shirt at 1.0 m everywhere
                        # and at 1.2 m on 98 % of its floor (with 0.02 only the floor fits: shirt 79-85 %)
    rate_hz: 10         # the paper's 10 fps
  head:
    rate_hz: 10

person:
  enabled: true
  clearance: 0.09       # passes the 25 cm sofa/tea-table gap
  # The person likes the sofa: one leg in ten ends in the 25 cm sofa/tea-table gap (entered from either
  # side), so that the map learnt from watching the person has a way through it (the paper's Fig. 7).
  favourites:
    - {position: [-0.6, 1.95], weight: 0.1, radius: 0.1}
  # A second person-like walker (a visitor: same orange shirt, khaki trousers, dark hair) that the
  # ceiling tracker must not mistake for the person; it walks in at t = 5 s. Fields: worlds/README.md.
  distractor:
    enabled: true

robot:
  x: 1.2                # starts in the open floor west of the docking station
  y: -0.4
  yaw: 180              # facing west
  clearance: 0.17       # 0.28 m wide Nao: the 25 cm gap is closed for it

sonar: {}

rates:
  physics_hz: 120
  control_hz: 10

occupancy:
  cell_size: 0.05

# Named robot start poses [x, y, yaw_deg] (runs may start the robot at one of them).
starts:
  dock: [1.8, -1.2, 0]          # in front of the docking station, facing it
  centre: [0.0, 0.3, 90]        # the open floor in the middle, facing north

# The narrow-path tests (the paper's Figs. 7 and 8). Test 1, the paper's Fig. 7 trial: the robot starts east
# of the sofa/tea-table gap, the person stands west of it. Through the gap the way is 1.9 m (the person's
# route); around the tea table it is 2.9 m. The start faces south-west past the table's corner (sonars 0.56
# and 0.49 m: G = 0.98, no reflex at the start); turned west to the gap, the sonars read 0.49 and 0.36 m and
# the reflex is about to fire. Test 2 is the other way through the gap. Test 3 runs with the late obstacle.
narrow_path:
  - start: [0.45, 1.8, -150]    # 0.55 m east of the tea table, 0.05 m east of the sofa's end
    person: [-1.4, 1.95]        # 0.3 m west of the tea table, in front of the sofa
  - start: [-1.85, 1.7, 0]      # west of the tea table, facing east along the gap
    person: [0.2, 1.95]         # 0.3 m east of the tea table, in front of the sofa
  - start: [-1.6, -1.6, 90]     # west of the dining corner, facing north
    person: [-1.6, 1.0]         # south-west of the tea table: the straight way passes the bookcase
    late_obstacle: true

# Put down after the map was learned (the paper's Fig. 8 Test 4): a crate between the bookcase and the open
# floor, leaving 0.15 m to the bookcase (closed for the robot and the person); the way round is to its east.
late_obstacle: {name: crate, kind: box, position: [-1.55, -0.2], yaw: 0, size: [0.8, 0.5, 0.45],
                colour: [0.55, 0.55, 0.6]}
