"""Tests of nao_bt.experiment.model_choice: --model presets, --model-override on top, a loaded map's configuration."""

from __future__ import annotations

import numpy as np
import pytest
from bt_fakes import corridor_map

from nao_bt.errors import ConfigError
from nao_bt.experiment.model_choice import LOADED_MAP_LABEL, apply_overrides, choose_model, with_config
from nao_bt.model.config import ActionConfig, DNFConfig, MapConfig, PlanningConfig
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.sensorimotor_map import SensorimotorMap


def test_paper_preset_has_table_a3s_obstacle_rates() -> None:
    """--model paper gives Table A3's tau_1 = 0.3 and tau_2 = 0.05, labelled paper."""
    choice = choose_model("paper", None)
    assert choice.label == "paper"
    assert (choice.config.obstacle.tau_1, choice.config.obstacle.tau_2) == (0.3, 0.05)


def test_override_applies_on_top_of_the_preset() -> None:
    """An override changes its field and leaves the preset's other values (tau_1 = 0.3 of paper) as they are."""
    choice = choose_model("paper", '{"planning": {"discount": 0.8}}')
    assert choice.config.planning.discount == 0.8 and choice.config.obstacle.tau_1 == 0.3
    assert choice.overrides == {"planning": {"discount": 0.8}} and choice.replaces_map


def test_without_model_a_loaded_map_keeps_its_own_configuration() -> None:
    """Without --model and --model-override the loaded map's configuration is the run's, labelled as such."""
    own = MapConfig(planning=PlanningConfig(discount=0.7))
    choice = choose_model(None, None, own)
    assert choice.config == own and choice.label == LOADED_MAP_LABEL and not choice.replaces_map


def test_override_without_model_starts_from_the_loaded_maps_configuration() -> None:
    """--model-override with --map and no --model changes the map's own configuration, not the defaults."""
    own = MapConfig(planning=PlanningConfig(discount=0.7))
    choice = choose_model(None, '{"gwr": {"a_t": 0.75}}', own)
    assert choice.config.planning.discount == 0.7 and choice.config.gwr.a_t == 0.75 and choice.replaces_map


@pytest.mark.parametrize(("model", "override", "named"), [
    ("papper", None, "--model"),
    (None, '{"planning": {"discont": 0.8}}', "discont"),
    (None, "[1, 2]", "--model-override"),
    (None, "{bad json", "--model-override"),
])
def test_bad_model_input_is_a_config_error_naming_it(model: str | None, override: str | None, named: str) -> None:
    """An unknown preset, an unknown field or a non-object override is a ConfigError naming what is wrong."""
    with pytest.raises(ConfigError, match=named):
        choose_model(model, override)


def test_apply_overrides_rejects_an_unknown_section() -> None:
    """An override of a section MapConfig does not have is a ConfigError naming the section."""
    with pytest.raises(ConfigError, match="planing"):
        apply_overrides(MapConfig(), {"planing": {"discount": 0.8}})


def _map_with_appearance() -> SensorimotorMap:
    smap = corridor_map()
    rng = np.random.default_rng(3)
    fs = FeatureSet(rng.uniform(0, 320, (20, 2)).astype(np.float32), rng.random((20, 128)).astype(np.float32), "sift")
    smap.observe_appearance((np.array([[150.0, 120.0]]), np.ones(1)), fs)
    return smap


def test_with_config_keeps_the_learned_state_under_the_new_configuration() -> None:
    """A map given another configuration keeps its neurons, connections, weights, appearance and counters."""
    smap = _map_with_appearance()
    pos, edges, c = smap.graph.positions().copy(), smap.graph.edges().copy(), smap.graph.weights().copy()
    w_fwd = smap.graph.action_weights()[0].copy()
    sets, samples, learned = smap.appearance.n_sets, smap.gwr.n_samples, smap.actions.n_learned
    cfg = MapConfig(action=ActionConfig(uphill_only=False), dnf=DNFConfig(proportional=False))
    out = with_config(smap, cfg)
    assert out.config == cfg and out.dnf.config == cfg.dnf and out.actions.config == cfg.action
    np.testing.assert_array_equal(out.graph.positions(), pos)
    np.testing.assert_array_equal(out.graph.edges(), edges)
    np.testing.assert_array_equal(out.graph.weights(), c)
    np.testing.assert_array_equal(out.graph.action_weights()[0], w_fwd)
    assert (out.appearance.n_sets, out.gwr.n_samples, out.actions.n_learned) == (sets, samples, learned) and sets > 0


def test_with_config_refuses_another_number_of_directions() -> None:
    """A configuration whose action directions do not fit the map's weights is a ConfigError."""
    cfg = MapConfig(action=ActionConfig(n_directions=24), dnf=DNFConfig(n=24))
    with pytest.raises(ConfigError, match="n_directions"):
        with_config(corridor_map(), cfg)
