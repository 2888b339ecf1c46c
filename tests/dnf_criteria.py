"""What a usable action layer (Eqs. 21-26) must do, as checks on a DNFConfig: shared by tests/test_dnf.py and benchmarks/scan_dnf.py."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from nao_bt.model.action_memory import von_mises_bump
from nao_bt.model.config import DNFConfig
from nao_bt.model.dnf import DNF

#: Euler steps a field gets to settle on a fixed input, [steps].
SETTLE_STEPS = 100
#: Largest share of the ring above g that still counts as a localized bump, [1].
MAX_BUMP_SHARE = 0.5


def bump(deg: float) -> np.ndarray:
    """An action-memory style input: a kappa = 8 von Mises bump at ``deg`` degrees, shape (36,)."""
    return von_mises_bump(math.radians(deg), 8.0)


def n_bumps(dnf: DNF) -> int:
    """Number of separate arcs of the ring where u > g (0 when the whole ring is above g: no arc)."""
    above = dnf.u > dnf.config.g
    if above.all():
        return 0
    return int(np.sum(above & ~np.roll(above, 1)))


def one_localized_bump(dnf: DNF) -> bool:
    """Exactly one arc above g, covering less than MAX_BUMP_SHARE of the ring."""
    return n_bumps(dnf) == 1 and float((dnf.u > dnf.config.g).mean()) < MAX_BUMP_SHARE


def angle_deg(dnf: DNF) -> float:
    """O^d in degrees in [0, 360) (nan without a bump)."""
    return math.degrees(dnf.desired_orientation()) % 360.0


def circ_deg(a: float, b: float) -> float:
    """|a - b| on the circle, [deg] (nan if either is nan)."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


def settled(config: DNFConfig, inp: np.ndarray, steps: int = SETTLE_STEPS) -> DNF:
    """A field from rest after ``steps`` Euler steps with a fixed input."""
    dnf = DNF(config)
    dnf.settle(inp, steps)
    return dnf


def single_input_gives_one_bump(config: DNFConfig) -> bool:
    """One input settles to one localized bump within 10 deg of it (at 0, 123 and 275 deg)."""
    for deg in (0.0, 123.0, 275.0):
        dnf = settled(config, bump(deg))
        if not (one_localized_bump(dnf) and circ_deg(angle_deg(dnf), deg) < 10.0):
            return False
    return True


def nearby_inputs_merge(config: DNFConfig) -> bool:
    """Inputs at 100 and 120 deg merge into one localized bump within 5 deg of 110 deg."""
    dnf = settled(config, bump(100.0) + bump(120.0))
    return one_localized_bump(dnf) and circ_deg(angle_deg(dnf), 110.0) < 5.0


def stronger_opposite_input_wins(config: DNFConfig) -> bool:
    """Of inputs at 35 and 215 deg (the second 0.9 times as strong), one localized bump within 10 deg of 35."""
    dnf = settled(config, bump(35.0) + 0.9 * bump(215.0))
    return one_localized_bump(dnf) and circ_deg(angle_deg(dnf), 35.0) < 10.0


def no_bump_at_rest(config: DNFConfig) -> bool:
    """Without input the field stays under g for 200 steps: no orientation."""
    return not settled(config, np.zeros(config.n), 200).has_bump()


def equal_opposite_inputs_pick_one(config: DNFConfig) -> bool:
    """Equal inputs at 30 and 210 deg leave one localized bump at one of them, not at their average."""
    dnf = settled(config, bump(30.0) + bump(210.0))
    a = angle_deg(dnf)
    return one_localized_bump(dnf) and min(circ_deg(a, 30.0), circ_deg(a, 210.0)) < 10.0


def follows_a_moved_input(config: DNFConfig) -> bool:
    """A settled bump moves to an input 90 deg away within 20 steps (it does not latch)."""
    dnf = settled(config, bump(30.0))
    dnf.settle(bump(120.0), 20)
    return one_localized_bump(dnf) and circ_deg(angle_deg(dnf), 120.0) < 10.0


def decays_without_input(config: DNFConfig) -> bool:
    """A bump is not self-sustained: 100 steps after the input goes, no neuron is above g."""
    dnf = settled(config, bump(200.0))
    dnf.settle(np.zeros(config.n), 100)
    return not dnf.has_bump()


#: The criteria both DNF parameter sets (tuned and Table A2's c = 0.3) must meet.
REQUIRED: dict[str, Callable[[DNFConfig], bool]] = {
    "one bump for one input": single_input_gives_one_bump,
    "nearby inputs merge": nearby_inputs_merge,
    "stronger opposite input wins": stronger_opposite_input_wins,
    "no bump at rest": no_bump_at_rest,
}
#: Further behaviour the tuned set was chosen for (reported by the scan, not required of c = 0.3).
FURTHER: dict[str, Callable[[DNFConfig], bool]] = {
    "equal opposite inputs pick one": equal_opposite_inputs_pick_one,
    "follows a moved input": follows_a_moved_input,
    "decays without input": decays_without_input,
}
