"""The two shipped follow trees: the paper's DNF-only following and ours with SteerToPerson; the protocol runs both."""

from __future__ import annotations

import math

import pytest
from bt_fakes import Harness, corridor_map, estimate, observation
from test_follow import CONTEXT, PX_PER_M

from nao_bt.bt.xml_loader import load_tree
from nao_bt.experiment.protocol import PHASES
from nao_bt.paths import TREES_DIR

PAPER = TREES_DIR / "follow_person.xml"
STEER = TREES_DIR / "follow_person_steer.xml"


def _leaves(path, main: str) -> list[str]:
    return [type(b).__name__ for b in load_tree(path, CONTEXT, main_tree=main).root.iterate()]


def test_the_papers_follow_tree_has_no_steer_to_person() -> None:
    """trees/follow_person.xml follows with NavigateDNF and the sonar reflex only: no SteerToPerson anywhere."""
    leaves = _leaves(PAPER, "FollowPersonTask")
    assert "SteerToPerson" not in leaves and {"NavigateDNF", "SonarReflex", "SetTargetPerson"} <= set(leaves)


def test_our_follow_tree_steers_before_the_dnf() -> None:
    """trees/follow_person_steer.xml ticks SteerToPerson before NavigateDNF."""
    leaves = _leaves(STEER, "FollowPersonSteerTask")
    assert leaves.index("SteerToPerson") < leaves.index("NavigateDNF")


def _active_leaves(path, main: str, person_m: float, ticks: int = 5) -> set[str]:
    """The leaves that commanded the body over a few ticks, the person ``person_m`` ahead along a corridor map."""
    h = Harness(path, corridor_map(), main_tree=main, context=CONTEXT)
    seen = set()
    for _ in range(ticks):
        h.tick(observation(h.t), estimate((100, 120), math.pi / 2, person_xy=(100 + person_m * PX_PER_M, 120), t=h.t))
        seen.add(h.io.active_leaf)
    return seen


@pytest.mark.parametrize(("path", "main", "leaf"), [(PAPER, "FollowPerson", "NavigateDNF"),
                                                     (STEER, "FollowPersonSteer", "SteerToPerson")])
def test_a_person_ahead_is_followed_by_the_trees_controller(path, main: str, leaf: str) -> None:
    """A person 3 m ahead on the map is followed by NavigateDNF in the paper's tree and by SteerToPerson in ours."""
    assert _active_leaves(path, main, 3.0) == {leaf}


@pytest.mark.parametrize(("path", "main"), [(PAPER, "FollowPerson"), (STEER, "FollowPersonSteer")])
def test_both_trees_stand_still_next_to_the_person(path, main: str) -> None:
    """With the person 0.6 m ahead both trees stand still (before the reflex would back away)."""
    assert _active_leaves(path, main, 0.6) == {"StandStill"}


def test_the_protocol_runs_both_follow_trees() -> None:
    """The default protocol's phases include the paper's follow_person and our follow_person_steer."""
    assert {"follow_person", "follow_person_steer"} <= set(PHASES)
