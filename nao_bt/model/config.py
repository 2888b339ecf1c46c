"""Frozen configuration of the sensorimotor map, with units; the defaults are the tuned preset (nao_bt.model.presets).

ObstacleConfig (Table A3) lives in obstacle.py, PlanningConfig in reward.py, AppearanceConfig in
appearance.py, RobotLearningConfig in exploration.py, PersonLearningConfig in map_growth.py and
ViewExplorationConfig in view_coverage.py, next to the equations they parametrize; they are re-exported here
and composed into MapConfig.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from nao_bt.errors import ConfigError
from nao_bt.model.appearance import AppearanceConfig
from nao_bt.model.exploration import RobotLearningConfig
from nao_bt.model.map_growth import PersonLearningConfig
from nao_bt.model.obstacle import ObstacleConfig
from nao_bt.model.reward import PlanningConfig
from nao_bt.model.view_coverage import ViewExplorationConfig

__all__ = ["ActionConfig", "AppearanceConfig", "DNFConfig", "GWRConfig", "MapConfig", "ObstacleConfig",
           "PersonLearningConfig", "PlanningConfig", "RobotLearningConfig",
           "ViewExplorationConfig"]


def _check(cls_name: str, name: str, value: float, lo: float | None = None, hi: float | None = None,
           lo_open: bool = False, hi_open: bool = False) -> None:
    """Raise ConfigError unless ``value`` is a finite number in the given range."""
    where = f"{cls_name}.{name}"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ConfigError(f"{where}: expected {'>' if lo_open else '>='} {lo}, got {value!r}")
    if hi is not None and (value > hi or (hi_open and value == hi)):
        raise ConfigError(f"{where}: expected {'<' if hi_open else '<='} {hi}, got {value!r}")


def _check_int(cls_name: str, name: str, value: int, lo: int) -> None:
    """Raise ConfigError unless ``value`` is an integer >= lo."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{cls_name}.{name}: expected an integer, got {value!r}")
    if value < lo:
        raise ConfigError(f"{cls_name}.{name}: expected >= {lo}, got {value!r}")


@dataclass(frozen=True)
class GWRConfig:
    """Spatial memory, Growing When Required network (Eqs. 1-12); defaults are Table A1.

    Attributes:
        sigma: width of the Gaussian activity of Eq. 1, [px] (ceiling-image pixels).
        eps_b: learning rate of the winner, epsilon_{i*} of Eq. 8, [1].
        eps_n: learning rate of the winner's neighbours, epsilon_n of Eq. 9, [1].
        tau_b: firing-counter rate of the winner, tau_b of Eq. 10, [1 per win].
        tau_n: firing-counter rate of the neighbours, tau_n of Eq. 11, [1 per win of a neighbour].
        mu: the counters decay towards mu * h0 (Eqs. 10-11), [1].
        h0: firing counter of a new neuron, [1].
        age_max: an edge older than this is removed (Eq. 12's age_m), [samples in which an end won].
        a_t: activity threshold for insertion (Eq. 4 condition 1), [1].
        h_t: firing-counter threshold for insertion (Eq. 4 condition 2), [1].
        initial_capacity: preallocated neurons (arrays double when full; not in the paper), [neurons].
    """

    sigma: float = 20.0  # [px]
    eps_b: float = 0.05  # [1]
    eps_n: float = 0.02  # [1]
    tau_b: float = 0.165  # [1]
    tau_n: float = 0.066  # [1]
    mu: float = 0.09  # [1]
    h0: float = 1.0  # [1]
    age_max: int = 50  # [steps]
    a_t: float = 0.7  # [1]
    h_t: float = 0.5  # [1]
    initial_capacity: int = 64  # [neurons]

    def __post_init__(self) -> None:
        n = type(self).__name__
        _check(n, "sigma", self.sigma, 0.0, lo_open=True)
        for name in ("eps_b", "eps_n", "tau_b", "tau_n", "mu", "a_t"):
            _check(n, name, getattr(self, name), 0.0, 1.0)
        _check(n, "h0", self.h0, 0.0, lo_open=True)
        _check(n, "h_t", self.h_t, 0.0)
        _check_int(n, "age_max", self.age_max, 1)
        _check_int(n, "initial_capacity", self.initial_capacity, 2)


@dataclass(frozen=True)
class ActionConfig:
    """Action memory, Sigma-Pi weights (Eqs. 14-20); Table A2 except kappa (in both presets).

    Attributes:
        n_directions: DNF neurons the weights project to, theta_k = 360 k / n degrees (Eq. 17), [1].
        kappa: concentration of the von Mises bumps of Eqs. 17-18, [1]. Table A2 prints 0 (a flat
            bump, which would teach no direction); 8 gives a half-width at half maximum of about 24 deg
            (about 50 deg full width), a few DNF neurons wide.
        eta: learning rate of Eq. 20, [1 per observed transition].
        uphill_only: Eq. 14 counts a transition i1 -> i2 only when the reward rises along it
            (r_i2 > r_i1), as reward spreads only downhill in Eq. 31; False sums every connection
            as printed (measured: the heading then points up to 75 deg off, docs/model.md).
        learn_all_winner_edges: Eq. 20 as printed: on every person sample all connections of the
            winner i* learn, each towards the bumps at its own orientation o_{i1 i*} and o_{i* i1}
            (Eqs. 15-18 use only neuron positions); False: only the connection just walked
            (previous winner -> winner) learns, on the samples where the winner changes.
    """

    n_directions: int = 36  # [1]
    kappa: float = 8.0  # [1]
    eta: float = 0.2  # [1]
    uphill_only: bool = True
    learn_all_winner_edges: bool = False

    def __post_init__(self) -> None:
        n = type(self).__name__
        _check_int(n, "n_directions", self.n_directions, 3)
        _check(n, "kappa", self.kappa, 0.0, 700.0)
        _check(n, "eta", self.eta, 0.0, 1.0, lo_open=True)
        for name in ("uphill_only", "learn_all_winner_edges"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{n}.{name}: expected true or false, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class DNFConfig:
    """Action layer, ring dynamic neural field (Eqs. 21-26); sigma, g, d, c_o from Table A2.

    Table A2's c = 0.3 is read as Eq. 22's inhibition (it lists Eq. 26's rotation constant separately
    as c_o); the default c = 4 departs from it. beta, h, tau and input_peak are not in the paper; the
    defaults were measured with c = 4 to select one bump and to follow a moved input, the paper
    preset's were chosen for c = 0.3 by benchmarks/scan_dnf.py (docs/model.md, Action layer).

    Attributes:
        n: neurons on the ring, 360 / n degrees apart, [1].
        sigma: width of the lateral excitation of Eq. 22, [neurons].
        beta: amplitude of the lateral excitation of Eq. 22, [1].
        c: global inhibition of Eq. 22 (a positive constant subtracted from every weight; Table A2:
            0.3), [1].
        g: offset of the sigmoid of Eq. 23, [1].
        h: resting potential of Eq. 21, [1].
        tau: time constant of Eq. 21 in field updates (one Euler step per update), [steps].
        input_peak: the input I of Eq. 14 is scaled so that its maximum is this value before it
            enters Eq. 21 (0 disables scaling), [1].
        d: dead band of Eq. 26, [rad].
        c_o: turn-rate command of Eq. 26 (normalized moveToward theta), [1].
        proportional: inside the dead band turn at c_o (O^d - O^p) / d instead of 0, so the heading
            error does not stay up to d while walking (continuous at the band's edge; outside it
            Eq. 26 as printed); False: Eq. 26 as printed everywhere.
    """

    n: int = 36  # [1]
    sigma: float = 2.0  # [neurons]
    beta: float = 6.0  # [1]
    c: float = 4.0  # [1]
    g: float = 3.0  # [1]
    h: float = -2.0  # [1]
    tau: float = 3.0  # [steps]
    input_peak: float = 8.0  # [1]
    d: float = 0.3  # [rad]
    c_o: float = 0.3  # [1]
    proportional: bool = True

    def __post_init__(self) -> None:
        n = type(self).__name__
        _check_int(n, "n", self.n, 3)
        _check(n, "sigma", self.sigma, 0.0, lo_open=True)
        _check(n, "beta", self.beta, 0.0)
        _check(n, "c", self.c, 0.0)
        _check(n, "g", self.g)
        _check(n, "h", self.h)
        _check(n, "tau", self.tau, 1.0)
        _check(n, "input_peak", self.input_peak, 0.0)
        _check(n, "d", self.d, 0.0, math.pi)
        _check(n, "c_o", self.c_o, 0.0, 1.0)
        if not isinstance(self.proportional, bool):
            raise ConfigError(f"{n}.proportional: expected true or false, got {self.proportional!r}")


_SECTIONS: dict[str, type] = {}


@dataclass(frozen=True)
class MapConfig:
    """Everything the sensorimotor map needs, one frozen section per part.

    Attributes:
        gwr: spatial memory (Table A1).
        action: action memory (Table A2, kappa changed).
        dnf: action layer (Table A2, c changed, and measured values).
        obstacle: obstacle interaction (Table A3; nao_bt.model.obstacle.ObstacleConfig).
        planning: reward spreading (nao_bt.model.reward.PlanningConfig).
        appearance: appearance memory (nao_bt.model.appearance.AppearanceConfig).
        robot_learning: learning from the robot's own walking, and its stop rule (beyond the paper;
            nao_bt.model.exploration.RobotLearningConfig).
        person_learning: when watching the person has taught the map enough (learn_map's stop rule;
            nao_bt.model.map_growth.PersonLearningConfig).
        view_exploration: when exploring for views is done and where it goes next (beyond the paper;
            nao_bt.model.view_coverage.ViewExplorationConfig).
    """

    gwr: GWRConfig = field(default_factory=GWRConfig)
    action: ActionConfig = field(default_factory=ActionConfig)
    dnf: DNFConfig = field(default_factory=DNFConfig)
    obstacle: ObstacleConfig = field(default_factory=ObstacleConfig)
    planning: PlanningConfig = field(default_factory=PlanningConfig)
    appearance: AppearanceConfig = field(default_factory=AppearanceConfig)
    robot_learning: RobotLearningConfig = field(default_factory=RobotLearningConfig)
    person_learning: PersonLearningConfig = field(default_factory=PersonLearningConfig)
    view_exploration: ViewExplorationConfig = field(default_factory=ViewExplorationConfig)

    def __post_init__(self) -> None:
        if self.action.n_directions != self.dnf.n:
            raise ConfigError(f"MapConfig.action.n_directions ({self.action.n_directions}) must equal "
                              f"MapConfig.dnf.n ({self.dnf.n})")

    def to_json(self) -> str:
        """The configuration as a JSON object string (sections of fields)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_dict(cls, data: Any, where: str = "config") -> "MapConfig":
        """Build a MapConfig from a dict of sections; unknown keys raise ConfigError naming them.

        Args:
            data: mapping section name -> mapping field -> value (missing ones take defaults).
            where: prefix for error messages (for example a file name).

        Returns:
            The configuration.
        """
        if not isinstance(data, dict):
            raise ConfigError(f"{where}: expected an object of sections, got {type(data).__name__}")
        kwargs: dict[str, Any] = {}
        for f in fields(cls):
            section_cls = _SECTIONS[f.name]
            sec = data.get(f.name, {})
            if not isinstance(sec, dict):
                raise ConfigError(f"{where}.{f.name}: expected an object, got {type(sec).__name__}")
            known = {g.name for g in fields(section_cls)}
            unknown = sorted(set(sec) - known)
            if unknown:
                raise ConfigError(f"{where}.{f.name}: unknown field(s) {', '.join(unknown)}")
            try:
                kwargs[f.name] = section_cls(**sec)
            except ConfigError as exc:
                raise ConfigError(f"{where}: {exc}") from None
            except TypeError as exc:
                raise ConfigError(f"{where}.{f.name}: {exc}") from None
        unknown = sorted(set(data) - set(kwargs))
        if unknown:
            raise ConfigError(f"{where}: unknown section(s) {', '.join(unknown)}")
        return cls(**kwargs)

    @classmethod
    def from_json(cls, text: str, where: str = "config") -> "MapConfig":
        """Parse the output of to_json (ConfigError on bad JSON or values)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"{where}: not valid JSON ({exc})") from None
        return cls.from_dict(data, where)


_SECTIONS.update(gwr=GWRConfig, action=ActionConfig, dnf=DNFConfig, obstacle=ObstacleConfig,
                 planning=PlanningConfig, appearance=AppearanceConfig, robot_learning=RobotLearningConfig,
                 person_learning=PersonLearningConfig, view_exploration=ViewExplorationConfig)
