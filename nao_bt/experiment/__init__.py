"""The paper's experiments: the run loop (Session), the protocol, the experimenter's hand, trial scoring, results.

Plots (matplotlib) are not imported here: use nao_bt.experiment.plots.
"""

from nao_bt.experiment.config import ProtocolConfig
from nao_bt.experiment.experimenter import drive_oracle, leading_config, open_spot, random_start, settle, waiting_person
from nao_bt.experiment.metrics import TrialResult, path_length, score_trial, soft_spl, spl
from nao_bt.experiment.pacing import Pacer
from nao_bt.experiment.protocol import EXTRA_PHASES, PHASES, Protocol, ProtocolResult, tree_path
from nao_bt.experiment.run_config import run_config
from nao_bt.experiment.session import TRAJECTORY_COLUMNS, RunLog, Session, ceiling_calibration
from nao_bt.experiment.summary import summarize
from nao_bt.experiment.trial_scoring import (
    GOAL_SUCCESS_M,
    OBJECT_NODE_RADIUS_PX,
    PERSON_SUCCESS_M,
    fetch_stages,
    follow_figures,
    map_coverage,
    score_walk,
    walked_path,
)

__all__ = [
    "EXTRA_PHASES",
    "GOAL_SUCCESS_M",
    "OBJECT_NODE_RADIUS_PX",
    "PERSON_SUCCESS_M",
    "PHASES",
    "TRAJECTORY_COLUMNS",
    "Pacer",
    "Protocol",
    "ProtocolConfig",
    "ProtocolResult",
    "RunLog",
    "Session",
    "TrialResult",
    "ceiling_calibration",
    "drive_oracle",
    "fetch_stages",
    "follow_figures",
    "leading_config",
    "map_coverage",
    "open_spot",
    "path_length",
    "random_start",
    "run_config",
    "score_trial",
    "score_walk",
    "settle",
    "soft_spl",
    "spl",
    "summarize",
    "tree_path",
    "waiting_person",
    "walked_path",
]
