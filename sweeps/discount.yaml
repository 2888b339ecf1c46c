# The reward-spreading discount on go_to_person: python -m nao_bt.sweep sweeps/discount.yaml (README: Sweeps).
worlds: [../worlds/home.yaml]      # relative paths are taken from this file's folder
seeds: 1-5                         # or a list: [1, 2, 7]
tasks: [go_to_person]              # protocol (the default), any task of nao_bt.run, or a tree file (.xml)
person_trials: 4                   # nao_bt.run --person-trials
# object_experiments: 4            # nao_bt.run --object-experiments (find_object: each explores afresh)
# quick: true                      # nao_bt.run --quick (the short protocol)
# time: 60                         # nao_bt.run --time: the budget of learn_map, explore_map, a tree file or each trial, [s] simulated
# presets: [paper, tuned]          # nao_bt.run --model: an axis of presets (names or YAML files); default: none
model:                             # MapConfig fields by section; a list is an axis of the grid, a value is fixed
  planning: {discount: [0.8, 0.9]}
out: ../runs/sweep-discount        # default: runs/sweep-<spec name> next to this file
