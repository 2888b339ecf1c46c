"""Tests of nao_bt.yaml_bounded: the bounded safe YAML loader keeps ordinary YAML working."""

from __future__ import annotations

import pytest
import yaml

from nao_bt.limits import YAML_DEPTH
from nao_bt.yaml_bounded import bounded_safe_load


def test_ordinary_aliases_and_merge_keys_still_work() -> None:
    """A few aliases and a merge key with an override load as with yaml.safe_load."""
    text = "base: &b {x: 1, y: 2}\nother:\n  <<: *b\n  y: 3\nlist: [*b, *b]\n"
    assert bounded_safe_load(text) == yaml.safe_load(text)


def test_nesting_up_to_the_limit_is_accepted() -> None:
    """Lists nested exactly YAML_DEPTH - 1 deep under the top mapping load."""
    text = "a: " + "[" * (YAML_DEPTH - 1) + "]" * (YAML_DEPTH - 1) + "\n"
    assert bounded_safe_load(text) is not None


def test_duplicate_keys_are_refused_with_their_line() -> None:
    """A key given twice in one mapping is an error at the second one's line."""
    with pytest.raises(yaml.YAMLError) as err:
        bounded_safe_load("a: 1\nb: 2\na: 3\n")
    assert err.value.problem_mark.line == 2


def test_a_wide_alias_fan_is_refused() -> None:
    """Aliases that would expand past the node limit are refused before anything is expanded."""
    levels = ["l0: &l0 [" + ", ".join(["x"] * 10) + "]"]
    levels += [f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]" for i in range(1, 7)]
    with pytest.raises(yaml.YAMLError, match="values"):
        bounded_safe_load("\n".join(levels))
