# A 7.5 x 5 m open-plan flat, unlike home.yaml: wider than deep, a living area in the west whose sofa stands
# out from the north wall with its arm 25 cm short of it (the person squeezes past the arm, the robot has to
# go round the sofa's south end), a dining table in the middle, and a kitchen in the east: a counter along
# the east wall and an island 0.6 m from it. World frame: x east, y north, metres; angles in degrees.
# Every field is documented in worlds/README.md; the figures are explained at the end of that file.
name: flat
seed: 0

room:
  width: 7.5            # along x [m]
  depth: 5.0            # along y [m]
  wall_height: 2.0      # [m]
  wall_thickness: 0.1   # [m]
  floor_colour: [0.92, 0.9, 0.88]
  floor_texture: textures/floor_wood.png
  wall_colour: [0.84, 0.86, 0.83]
  wall_texture: null
  texture_tile: 1.0

furniture:
  # Living area. The sofa's back faces east (yaw -90: its back on +x), the seat faces the TV in the west;
  # its north arm ends at y = 2.25 m, 25 cm from the north wall.
  - {name: sofa, kind: sofa, position: [-1.0, 1.15], yaw: -90, size: [2.2, 0.9, 0.8],
     colour: [0.9, 0.95, 1.0], texture: textures/fabric.png}
  - {name: coffee_table, kind: box, position: [-2.3, 1.15], yaw: 90, size: [1.0, 0.5, 0.42],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  - {name: tv_sideboard, kind: box, position: [-3.525, 1.15], yaw: 90, size: [1.6, 0.45, 0.5],
     colour: [0.8, 0.8, 0.8], texture: textures/dark_wood.png}
  # Armchair in the south-west corner, turned to face north-east.
  - {name: armchair, kind: armchair, position: [-3.1, -1.8], yaw: 135, size: [0.85, 0.85, 0.8],
     colour: [1.0, 0.9, 0.8], texture: textures/fabric.png}
  - {name: floor_lamp, kind: cylinder, position: [-3.45, -0.6], size: [0.3, 0.3, 0.95], colour: [0.35, 0.35, 0.38]}
  # Dining table (the Nao fits under its top) with two chairs on each long side.
  - {name: dining_table, kind: table, position: [0.9, -1.0], yaw: 0, size: [1.6, 0.9, 0.75],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  - {name: chair_nw, kind: chair, position: [0.5, -0.325], yaw: 0, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  - {name: chair_ne, kind: chair, position: [1.3, -0.325], yaw: 0, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  - {name: chair_sw, kind: chair, position: [0.5, -1.675], yaw: 180, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  - {name: chair_se, kind: chair, position: [1.3, -1.675], yaw: 180, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  # Kitchen: a counter along the east wall from the north wall to y = -0.6, an island 0.6 m west of it.
  - {name: counter, kind: box, position: [3.45, 0.95], yaw: 0, size: [0.6, 3.1, 0.9],
     colour: [0.9, 0.9, 0.92]}
  - {name: island, kind: box, position: [2.25, 1.3], yaw: 90, size: [1.2, 0.6, 0.9],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  # Low bookcase against the south wall, east of the dining table.
  - {name: bookcase, kind: shelf, position: [2.8, -2.325], yaw: 0, size: [1.6, 0.35, 0.9],
     colour: [1.0, 1.0, 1.0], texture: textures/book_spines.png}

objects:
  # The same six everyday objects as in home.yaml, in other places; candidates: where object-finding
  # experiments may move them.
  - {name: book, shape: box, size: [0.17, 0.04, 0.24], support: coffee_table, position: [-2.3, 0.95], yaw: 90,
     texture: textures/book_cover.png, graspable: true,
     candidates: [{support: dining_table, position: [0.5, -1.0]}, {support: bookcase, position: [2.3, -2.325]},
                  {support: tv_sideboard, position: [-3.525, 0.65], yaw: -90}]}
  - {name: bottle, shape: cylinder, size: [0.08, 0.08, 0.26], support: counter, position: [3.45, 0.1],
     texture: textures/bottle_label.png, graspable: true,
     candidates: [{support: island, position: [2.25, 1.7]}, {support: dining_table, position: [1.35, -1.0]},
                  {support: tv_sideboard, position: [-3.525, 1.65]}]}
  - {name: cup, shape: cylinder, size: [0.09, 0.09, 0.11], support: dining_table, position: [0.95, -1.05],
     texture: textures/cup_pattern.png, graspable: true,
     candidates: [{support: island, position: [2.25, 0.95]}, {support: counter, position: [3.45, 1.5]},
                  {support: coffee_table, position: [-2.3, 1.45]}]}
  - {name: plant, shape: cylinder, size: [0.4, 0.4, 0.7], support: floor, position: [-3.35, 2.2],
     texture: textures/plant_leaves.png,
     candidates: [[1.6, 2.2], [-0.2, -2.2], [3.4, -1.05]]}
  - {name: picture, shape: box, size: [0.6, 0.03, 0.45], support: wall, position: [0.9, 2.5, 0.75],
     texture: textures/painting.png,
     candidates: [[-1.6, -2.5, 0.75], [-3.75, -0.05, 0.75], [-2.5, 2.5, 0.75]]}
  - {name: docking_station, shape: box, size: [0.4, 0.35, 0.15], support: floor, position: [-1.0, -2.3], yaw: 180,
     texture: textures/dock_panel.png,
     candidates: [{position: [3.55, -1.85], yaw: -90}, {position: [-3.55, 0.0], yaw: 90}]}

cameras:
  ceiling:
    model: fisheye
    height: 2.7         # above the room centre [m]
    fov_deg: null       # fitted to the floor with the margin
    margin: 0.2
    rate_hz: 10
  head:
    rate_hz: 10

person:
  enabled: true
  clearance: 0.09
  # The person likes the corner behind the sofa's arm: one leg in ten ends in the 25 cm gap between the arm
  # and the north wall (as home.yaml's person likes its sofa gap), so that the map has a way through it.
  favourites:
    - {position: [-1.0, 2.375], weight: 0.1, radius: 0.1}

robot:
  x: 0.5                # the open floor between the sofa, the dining table and the island
  y: 0.6
  yaw: 0
  clearance: 0.17

sonar: {}

rates:
  physics_hz: 240
  control_hz: 10

occupancy:
  cell_size: 0.05

# Test 1: the robot east of the sofa near the north wall, the person west of it: the person's way past the
# arm is short, the robot's way round the sofa's south end long. Test 2 the other way. Test 3: up the 0.6 m
# kitchen corridor between the island and the counter, blocked by the late obstacle.
narrow_path:
  - start: [-0.2, 1.95, 150]
    person: [-1.9, 2.25]
  - start: [-1.95, 2.05, 0]
    person: [-0.2, 2.3]
  - start: [2.85, -0.9, 90]
    person: [2.85, 2.2]
    late_obstacle: true

# A laundry basket put down in the kitchen corridor after the map was learned: 5 cm from the island and the
# counter, so the way to the north-east corner is round the island's west side.
late_obstacle: {name: laundry_basket, kind: box, position: [2.85, 0.9], yaw: 0, size: [0.5, 0.45, 0.5],
                colour: [0.45, 0.5, 0.62]}
