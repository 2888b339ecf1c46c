"""What a loaded tree may use besides the blackboard: paths, the feature extractor, the clock; never the simulator."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import py_trees

from nao_bt.bt import blackboard as bbk
from nao_bt.geometry import CeilingCameraModel


def blackboard_time() -> float:
    """Time of the newest observation on the blackboard, [s]; 0.0 before the first one."""
    key = bbk.key(bbk.OBSERVATION)
    if not py_trees.blackboard.Blackboard.exists(key):
        return 0.0
    obs = py_trees.blackboard.Blackboard.get(key)
    return 0.0 if obs is None else float(obs.t)


@dataclass(frozen=True)
class TreeContext:
    """Everything leaves get at construction time, apart from the blackboard.

    Attributes:
        base_dir: directory against which relative file ports (query images) are resolved;
            None: the directory of the tree file being loaded.
        extractor: a perception FeatureExtractor (``extract(image) -> FeatureSet``) used by
            SetTargetObject for its query image and by LearnAppearance when the blackboard
            holds a head image but no features; None if not available.
        load_image: reads a query image file (``path -> image``); None: use
            ``nao_bt.perception.features.load_query_image`` when it exists.
        map_factory: makes an empty SensorimotorMap for ObservePerson when the blackboard
            has none; None: ObservePerson fails without a map.
        control_period: the run loop's tick period, [s].
        clock: returns the current simulated time, [s]; None: the time of the observation
            on the blackboard (so timeouts follow simulated, not wall-clock, time).
        calibration: the ceiling camera's model (what an installer measures once), which turns
            ceiling-image pixels into floor distances; None: leaves that need floor distances
            raise RuntimeError when ticked.
        params: extra named settings for leaves (free-form, read-only).
    """

    base_dir: Path | None = None
    extractor: Any = None
    load_image: Callable[[Path], Any] | None = None
    map_factory: Callable[[], Any] | None = None
    control_period: float = 0.1  # [s]
    clock: Callable[[], float] | None = None
    calibration: CeilingCameraModel | None = None
    params: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def now(self) -> float:
        """The current simulated time, [s]."""
        return float(self.clock()) if self.clock is not None else blackboard_time()

    def require_calibration(self, leaf: str) -> CeilingCameraModel:
        """The ceiling camera's model, for a leaf that measures floor distances.

        Args:
            leaf: the leaf's name, for the error message.

        Raises:
            RuntimeError: the context has no calibration (whoever built it forgot it).
        """
        if self.calibration is None:
            raise RuntimeError(f"leaf {leaf!r} measures floor distances but TreeContext.calibration is None")
        return self.calibration

    def resolve(self, path: str) -> Path:
        """Resolve a file port against base_dir (absolute paths are kept).

        Args:
            path: the port's text.

        Returns:
            The path.
        """
        p = Path(path).expanduser()
        if p.is_absolute() or self.base_dir is None:
            return p
        return self.base_dir / p
