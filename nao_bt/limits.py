"""Limits on every input file, declared once: sizes, depths, lengths, counts and number ranges, with units.

Each loader checks its input against these before any work (before parsing where the limit is a size,
before allocating where it is a count); a violation is the format's NaoBtError subclass naming the file
and the field. The values are generous for real inputs (the shipped worlds, trees and maps are one to
three orders of magnitude below each) and small enough that the worst accepted input is parsed in well
under a second and a few hundred MB.
"""

from __future__ import annotations

# ---------------------------------------------------------------------------------------------- files
#: Largest world YAML file, [bytes] (the shipped worlds are about 6 kB; PyYAML reads some 300 kB/s).
WORLD_FILE_BYTES: int = 128_000
#: Largest model preset YAML file (nao_bt/model/presets/*.yaml or a user's), [bytes] (the shipped ones are about 8 kB).
MODEL_FILE_BYTES: int = 64_000
#: Largest tree XML file (each file, includes too), [bytes].
TREE_FILE_BYTES: int = 2_000_000
#: Largest map .npz file on disk, [bytes].
MAP_FILE_BYTES: int = 256 << 20
#: Largest uncompressed member of a map .npz, from the zip header before reading it, [bytes].
MAP_MEMBER_BYTES: int = 256 << 20
#: Largest sum of the uncompressed members of a map .npz, [bytes].
MAP_TOTAL_BYTES: int = 512 << 20
#: Most members in a map .npz, [1].
MAP_MEMBERS: int = 64
#: Largest trajectory CSV file, [bytes].
CSV_FILE_BYTES: int = 100_000_000
#: Largest image file (texture or query image), [bytes].
IMAGE_FILE_BYTES: int = 64_000_000

# ---------------------------------------------------------------------------------------------- YAML
#: Deepest nesting of mappings and lists in a world file, [levels].
YAML_DEPTH: int = 32
#: Most alias uses (``*name``) in a world file, [1]; aliases of mappings or lists count their whole size.
YAML_ALIASES: int = 100
#: Most nodes (scalars, lists, mappings) in a world file, counting each alias' expanded size, [1].
YAML_NODES: int = 10_000
#: Longest integer literal in a world file, [digits].
YAML_INT_DIGITS: int = 20

# ---------------------------------------------------------------------------------------------- strings
#: Longest string value in a world file (names, kinds), [characters].
STRING_CHARS: int = 200
#: Longest path in a world file (texture, trajectory CSV), [characters].
PATH_CHARS: int = 1024
#: Longest component of such a path, [characters] (the usual file-system limit).
PATH_PART_CHARS: int = 255

# ---------------------------------------------------------------------------------------------- world numbers
#: Largest room side (width, depth), [m].
ROOM_SIDE_M: float = 100.0
#: Largest wall height, [m].
WALL_HEIGHT_M: float = 20.0
#: Largest wall thickness, furniture or object side, texture tile and clearance, [m].
LENGTH_M: float = 100.0
#: Largest mass of a non-static piece of furniture, [kg].
MASS_KG: float = 10_000.0
#: Largest magnitude of an angle in a world file, [deg].
ANGLE_DEG: float = 3600.0
#: Largest physics rate, [Hz].
PHYSICS_HZ: float = 10_000.0
#: Largest control (and camera) rate, [Hz].
CONTROL_HZ: float = 1_000.0
#: Smallest control rate, [Hz].
CONTROL_HZ_MIN: float = 0.1
#: Most physics steps per control tick, [1].
STEPS_PER_TICK: int = 1_000
#: Smallest and largest occupancy-grid cell, [m]; the grid must also have at most GRID_CELLS cells.
CELL_SIZE_MIN_M: float = 0.005
CELL_SIZE_MAX_M: float = 0.25
#: Most cells of one occupancy grid, [cells].
GRID_CELLS: int = 4_000_000
#: Largest magnitude of any other real number in a world file (camera, walk, sonar, person fields), [field unit].
WORLD_NUMBER_ABS: float = 1e6
#: Largest magnitude of any other integer in a world file, [1].
WORLD_INT_ABS: int = 100_000
#: Largest world seed (numpy seeds are unsigned 64-bit), [1].
SEED_MAX: int = (1 << 63) - 1
#: Most pixels of a simulated camera image (width x height), [px].
CAMERA_PIXELS: int = 4_194_304
#: Most pieces of furniture, and most objects, in one world, [1].
WORLD_ITEMS: int = 100
#: Most named robot starts in one world, [1] (each is checked against every piece of furniture).
WORLD_STARTS: int = 20
#: Most candidate placements of one object, and most narrow-path tests, in one world, [1].
WORLD_CANDIDATES: int = 20

# ---------------------------------------------------------------------------------------------- images
#: Most pixels (width x height, read from the file header before decoding) of a texture, [px].
TEXTURE_PIXELS: int = 16_777_216
#: Most pixels of all distinct textures of one world together, [px].
TEXTURE_TOTAL_PIXELS: int = 67_108_864
#: Most pixels of a query image, read from its header before decoding (a 12 MP photo is fine), [px].
QUERY_DECODE_PIXELS: int = 50_000_000
#: A query image is downscaled (aspect kept) so that its longer side is at most this before features, [px].
QUERY_MAX_SIDE: int = 1024

# ---------------------------------------------------------------------------------------------- trees
#: Deepest element nesting in one tree file, [levels].
TREE_DEPTH: int = 64
#: Most elements in one tree file, [1].
TREE_ELEMENTS: int = 10_000
#: Most behaviours of the executed tree after expanding every SubTree, [nodes].
TREE_NODES: int = 10_000
#: Deepest nesting of the executed tree after expanding every SubTree (elements plus SubTree wrappers), [levels].
TREE_EXPANDED_DEPTH: int = 200
#: Deepest nesting of SubTrees, [levels].
SUBTREE_DEPTH: int = 32
#: Deepest nesting of <include> files, [levels].
INCLUDE_DEPTH: int = 8
#: Most distinct files one tree may include (directly or through other includes), [files].
TREE_INCLUDES: int = 64
#: Longest attribute value in a tree file, [characters].
TREE_ATTR_CHARS: int = 4096

# ---------------------------------------------------------------------------------------------- maps
#: Most neurons of a map (also the largest initial capacity), [neurons] (learned maps have hundreds).
MAP_NEURONS: int = 20_000
#: Most edges of a map, [edges].
MAP_EDGES: int = 200_000
#: Most action directions (and DNF neurons), [1].
MAP_DIRECTIONS: int = 360
#: Most appearance sets a memory may hold per neuron (capacity), [sets].
MAP_APPEARANCE_SETS: int = 10_000
#: Most stored appearance sets in a map file, [sets].
MAP_STORED_SETS: int = 1_000_000
#: Most keypoints of one appearance set, [1]; the memory rebuilt from a file (stored sets x this x descriptor
#: bytes) must also fit in MAP_MEMBER_BYTES.
MAP_SET_FEATURES: int = 4096
#: Most descriptors per neuron, [1].
MAP_NEURON_DESCRIPTORS: int = 1_000_000
#: Longest descriptor, [elements] (SIFT: 128 floats, ORB: 32 bytes).
MAP_DESCRIPTOR_DIM: int = 128
#: Largest magnitude of a neuron position, [px] (a ceiling image is about a thousand pixels wide).
MAP_POSITION_ABS: float = 1e6
#: Largest magnitude of any other stored real number (counters, weights, activations, config), [field unit].
MAP_VALUE_ABS: float = 1e9
#: Largest magnitude of a stored integer counter (samples seen, transitions learned), [1].
MAP_COUNT_MAX: int = 2**53
#: Longest map config JSON text, [characters].
MAP_CONFIG_CHARS: int = 100_000
#: Deepest nesting of the map config JSON, [levels].
MAP_CONFIG_DEPTH: int = 8

# ---------------------------------------------------------------------------------------------- CSV
#: Most data rows of a trajectory CSV, [rows] (14 h at 10 Hz; read at some 150,000 rows/s).
CSV_ROWS: int = 500_000
#: Longest field of a trajectory CSV, [characters].
CSV_FIELD_CHARS: int = 1_000
#: Most fields of a trajectory CSV row, [1].
CSV_FIELDS: int = 64
#: Largest magnitude of a time stamp, [s].
CSV_TIME_ABS_S: float = 1e9
#: Largest magnitude of a coordinate, [px or m, the file's unit].
CSV_COORD_ABS: float = 1e6
