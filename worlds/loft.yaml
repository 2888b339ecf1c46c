# A small L-shaped loft, 4.4 x 5.2 m with a 1.7 x 2.1 m stairwell walled off in the north-east corner (a 2 m
# high block): the bed in the north-west, a loveseat facing south whose east arm leaves a 25 cm pinch to the
# stairwell's corner (the person slips through, the robot goes the long way round the loveseat's west end),
# a coffee table in front of it, a kitchen counter on the south wall, a bookshelf on the west wall and a round
# dining table in the south-east. Unlike home.yaml and flat.yaml: smaller, not a rectangle, and the gap is
# a pinch between two corners in the middle of the room. World frame: x east, y north, metres; degrees.
# Every field is documented in worlds/README.md.
name: loft
seed: 0

room:
  width: 4.4            # along x [m]
  depth: 5.2            # along y [m]
  wall_height: 2.0      # [m]
  wall_thickness: 0.1   # [m]
  floor_colour: [0.85, 0.88, 0.92]
  floor_texture: textures/floor_wood.png
  wall_colour: [0.9, 0.88, 0.84]
  wall_texture: null
  texture_tile: 1.0

furniture:
  # The stairwell: a closed block from the floor to the ceiling's height of the walls; it makes the room an L.
  - {name: stairwell, kind: box, position: [1.35, 1.55], yaw: 0, size: [1.7, 2.1, 2.0], colour: [0.88, 0.86, 0.8]}
  - {name: bed, kind: box, position: [-1.2, 1.925], yaw: 0, size: [2.0, 1.35, 0.5],
     colour: [1.0, 1.0, 1.0], texture: textures/fabric.png}
  - {name: nightstand, kind: box, position: [0.05, 2.38], yaw: 0, size: [0.4, 0.4, 0.5],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  # Loveseat, back to the north (yaw 0), its east arm at x = 0.25 m, 25 cm west of the stairwell's corner.
  - {name: loveseat, kind: sofa, position: [-0.55, 0.125], yaw: 0, size: [1.6, 0.85, 0.8],
     colour: [1.0, 0.92, 0.85], texture: textures/fabric.png}
  - {name: coffee_table, kind: box, position: [-0.55, -1.25], yaw: 0, size: [0.9, 0.5, 0.4],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  - {name: bookshelf, kind: shelf, position: [-2.025, -1.3], yaw: 90, size: [1.2, 0.35, 0.9],
     colour: [1.0, 1.0, 1.0], texture: textures/book_spines.png}
  - {name: counter, kind: box, position: [-0.5, -2.3], yaw: 0, size: [2.2, 0.6, 0.9], colour: [0.92, 0.92, 0.9]}
  - {name: round_table, kind: cylinder, position: [1.35, -1.2], size: [0.8, 0.8, 0.75],
     colour: [1.0, 1.0, 1.0], texture: textures/dark_wood.png}
  - {name: chair_n, kind: chair, position: [1.35, -0.55], yaw: 0, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}
  - {name: chair_s, kind: chair, position: [1.35, -1.85], yaw: 180, size: [0.45, 0.45, 0.9],
     colour: [0.85, 0.85, 0.85], texture: textures/dark_wood.png}

objects:
  - {name: book, shape: box, size: [0.17, 0.04, 0.24], support: nightstand, position: [0.05, 2.38], yaw: 0,
     texture: textures/book_cover.png, graspable: true,
     candidates: [{support: counter, position: [-1.2, -2.3]}, {support: bookshelf, position: [-2.025, -1.0], yaw: -90},
                  {support: bed, position: [-1.2, 1.6]}]}
  - {name: bottle, shape: cylinder, size: [0.08, 0.08, 0.26], support: counter, position: [0.2, -2.3],
     texture: textures/bottle_label.png, graspable: true,
     candidates: [{support: round_table, position: [1.15, -1.2]}, {support: bookshelf, position: [-2.025, -1.6]},
                  {support: coffee_table, position: [-0.85, -1.25]}]}
  - {name: cup, shape: cylinder, size: [0.09, 0.09, 0.11], support: round_table, position: [1.55, -1.2],
     texture: textures/cup_pattern.png, graspable: true,
     candidates: [{support: counter, position: [-0.6, -2.3]}, {support: bed, position: [-1.9, 2.2]},
                  {support: coffee_table, position: [-0.3, -1.25]}]}
  - {name: plant, shape: cylinder, size: [0.4, 0.4, 0.7], support: floor, position: [2.0, 0.25],
     texture: textures/plant_leaves.png,
     candidates: [[2.0, -2.4], [-1.9, -2.3]]}
  - {name: picture, shape: box, size: [0.6, 0.03, 0.45], support: wall, position: [-2.2, -0.1, 0.75],
     texture: textures/painting.png,
     candidates: [[1.0, -2.6, 0.75], [2.2, -0.6, 0.75], [-1.2, 2.6, 0.8]]}
  - {name: docking_station, shape: box, size: [0.4, 0.35, 0.15], support: floor, position: [2.0, -0.7], yaw: -90,
     texture: textures/dock_panel.png,
     candidates: [{position: [-2.0, 0.9], yaw: 90}, {position: [0.75, -2.4], yaw: 180}]}

cameras:
  ceiling:
    model: fisheye
    height: 2.7
    fov_deg: null
    margin: 0.2
    rate_hz: 10
  head:
    rate_hz: 10

person:
  enabled: true
  clearance: 0.09
  # As in home.yaml: one leg in ten ends in the pinch between the loveseat's arm and the stairwell.
  favourites:
    - {position: [0.375, 0.525], weight: 0.1, radius: 0.1}

robot:
  x: 0.6                # south of the stairwell, east of the loveseat, facing west
  y: -0.15
  yaw: 180
  clearance: 0.17

sonar: {}

rates:
  physics_hz: 240
  control_hz: 10

occupancy:
  cell_size: 0.05

# Test 1: from behind the loveseat to the person south of the stairwell: through the pinch about 1.2 m, round
# the loveseat's west end about 6 m. Test 2 the other way. Test 3: from west of the coffee table to east of
# it, the way north of the table (0.7 m wide) blocked by the late obstacle, south of it 0.5 m wide.
narrow_path:
  - start: [-0.1, 0.95, -30]
    person: [0.75, 0.2]
  - start: [0.9, 0.1, 135]
    person: [-0.3, 0.95]
  - start: [-1.6, -1.1, 0]
    person: [0.45, -1.1]
    late_obstacle: true

late_obstacle: {name: crate, kind: box, position: [-0.55, -0.65], yaw: 0, size: [0.6, 0.55, 0.45],
                colour: [0.55, 0.55, 0.6]}
