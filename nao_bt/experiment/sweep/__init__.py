"""Grids of runs (worlds x tasks x model overrides x seeds) on a process pool or a Ray cluster, with tidy tables."""

from nao_bt.experiment.sweep.cell import CELL_FILE, OUT_TOKEN, PYTHON_TOKEN, Cell, is_complete
from nao_bt.experiment.sweep.execute import Outcome, run_command
from nao_bt.experiment.sweep.runner import STATE_FILE, SweepResult, plan, run_sweep, write_tables
from nao_bt.experiment.sweep.spec import TASK_NAMES, SweepSpec, load_spec, seed_list
from nao_bt.experiment.sweep.tables import mean_ci, wilson

__all__ = [
    "CELL_FILE",
    "OUT_TOKEN",
    "PYTHON_TOKEN",
    "STATE_FILE",
    "TASK_NAMES",
    "Cell",
    "Outcome",
    "SweepResult",
    "SweepSpec",
    "is_complete",
    "load_spec",
    "mean_ci",
    "plan",
    "run_command",
    "run_sweep",
    "seed_list",
    "wilson",
    "write_tables",
]
