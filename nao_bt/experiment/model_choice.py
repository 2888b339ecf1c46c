"""Which MapConfig a run uses: a preset (--model), field overrides on top (--model-override), a loaded map's own."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any

from nao_bt.errors import ConfigError
from nao_bt.model.config import MapConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap

#: model_preset label of a run that uses a loaded map's own configuration (--map without --model).
LOADED_MAP_LABEL: str = "loaded map"
#: model_preset label of a run without --model that learns its map (MapConfig(): the tuned defaults).
DEFAULT_LABEL: str = "tuned"


@dataclass(frozen=True)
class ModelChoice:
    """The configuration a run's maps use and where it came from.

    Attributes:
        config: the MapConfig of a map learned in the run, and of a loaded map when ``replaces_map``.
        label: the preset's label ("paper", "tuned", a YAML file's path), or LOADED_MAP_LABEL.
        overrides: the parsed --model-override sections of fields, or None.
        replaces_map: a map loaded with --map gets ``config`` instead of its own (--model or
            --model-override given).
    """

    config: MapConfig
    label: str
    overrides: dict[str, Any] | None = None
    replaces_map: bool = False


def parse_overrides(text: str | None) -> dict[str, Any] | None:
    """The sections of fields of --model-override's JSON text (None without it).

    Raises:
        ConfigError: not valid JSON, or not an object of sections.
    """
    if text is None:
        return None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"--model-override: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"--model-override: expected an object of sections, got {type(data).__name__}")
    return data


def apply_overrides(base: MapConfig, overrides: dict[str, Any] | None, where: str = "--model-override") -> MapConfig:
    """``base`` with the given fields changed (every other field as in ``base``).

    Args:
        base: the configuration to start from.
        overrides: sections of fields, e.g. {"planning": {"discount": 0.8}}, or None.
        where: prefix of error messages.

    Raises:
        ConfigError: an unknown section or field, or a value out of range (named).
    """
    if not overrides:
        return base
    merged = dataclasses.asdict(base)
    for sec, fields in overrides.items():
        if sec in merged and isinstance(fields, dict):
            merged[sec] = {**merged[sec], **fields}
        else:
            merged[sec] = fields  # from_dict names the unknown section or the non-object
    return MapConfig.from_dict(merged, where=where)


def choose_model(model: str | None, override_text: str | None, loaded: MapConfig | None = None) -> ModelChoice:
    """The run's configuration from --model, --model-override and the loaded map's own.

    The base is the preset of ``model`` when given; else a loaded map's own configuration; else
    MapConfig() (the tuned defaults). The overrides apply on top of the base.

    Args:
        model: --model: "paper", "tuned" or a YAML file (nao_bt.model.presets.load_model_config), or None.
        override_text: --model-override's JSON text, or None.
        loaded: the configuration of a map loaded with --map, or None.

    Raises:
        ConfigError: a bad preset, file or override (named).
    """
    overrides = parse_overrides(override_text)
    if model is not None:
        from nao_bt.model.presets import load_model_config

        try:
            base, label = load_model_config(model)
        except ConfigError as exc:
            raise ConfigError(f"--model {model}: {exc}") from None
    elif loaded is not None:
        base, label = loaded, LOADED_MAP_LABEL
    else:
        base, label = MapConfig(), DEFAULT_LABEL
    cfg = apply_overrides(base, overrides)
    return ModelChoice(cfg, label, overrides, replaces_map=model is not None or overrides is not None)


def with_config(smap: SensorimotorMap, config: MapConfig) -> SensorimotorMap:
    """A map with the learned state of ``smap`` (neurons, connections, weights, appearance, DNF) and ``config``.

    The state is carried over as nao_bt.model.persistence.load_map restores it; the appearance
    memory is rebuilt under the new configuration's limits.

    Args:
        smap: the map (e.g. loaded with --map); its graph is shared with the result, so use only the result
            afterwards.
        config: the configuration to use from now on.

    Raises:
        ConfigError: ``config`` has another number of action directions than the map's weights.
    """
    from nao_bt.model.appearance import AppearanceMemory

    if config.action.n_directions != smap.config.action.n_directions:
        raise ConfigError(f"--model: action.n_directions {config.action.n_directions} does not fit the loaded map "
                          f"({smap.config.action.n_directions} directions per connection)")
    appearance = AppearanceMemory.from_arrays(smap.appearance.to_arrays(), config.appearance)
    out = SensorimotorMap(config, graph=smap.graph, appearance=appearance)
    out.dnf.u[:] = smap.dnf.u
    out.prev_winner = smap.prev_winner
    out.gwr.n_samples = smap.gwr.n_samples
    out.actions.n_learned = smap.actions.n_learned
    return out
