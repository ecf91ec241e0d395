"""Source points: what a reader hands over before names are mapped onto a rig.

Every reader (BVH, C3D, CSV, NPZ) returns :class:`SourcePoints`: named 3D trajectories in the
file's own length unit and axes, with whatever the file says about its unit, rate and up axis
(``None`` where it says nothing; the caller then needs the user or a name map to say it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Container

import numpy as np

from ..auto_map import Skeleton


def unique_name(base: str, taken: Container[str], sep: str = "") -> str:
    """``base``, or ``base{sep}2``, ``base{sep}3``, ... : the first not in ``taken`` (a reader's rule
    for repeated point names: BVH End Sites, repeated C3D labels)."""
    name, k = base, 1
    while name in taken:
        k += 1
        name = f"{base}{sep}{k}"
    return name


@dataclass(frozen=True)
class SourcePoints:
    """Named trajectories as read from a file.

    Attributes
    ----------
    names:
        Point names (BVH joints incl. ``<Parent>_End`` End Sites, C3D marker labels, CSV columns).
    positions:
        ``(F, N, 3)`` in the file's unit; ``NaN`` where a sample is missing.
    source:
        The file path.
    fmt:
        ``"bvh"``, ``"c3d"``, ``"csv"`` or ``"npz"``.
    unit:
        Length unit the file declares (``None``: the file does not say).
    fps:
        Frame rate the file declares (``None``: the file does not say).
    up_axis:
        Up axis the file or its format convention declares (``None``: unknown).
    first_frame:
        Frame number of row 0 in the file's own 0-based numbering.
    parameters:
        Subject parameters in millimetres (C3D ``PROCESSING``), for marker formulas.
    meta:
        Anything else worth keeping (format details, take metadata from NPZ/CSV).
    skeleton:
        The joint tree and rest pose when the format has one (BVH), for automatic mapping
        (:mod:`wasou_ik.auto_map`); ``None`` otherwise.
    filled:
        ``(F, N)`` bool, True where a present sample was gap-filled, not measured (NPZ
        ``filled``); ``None``: none was.
    """

    names: tuple[str, ...]
    positions: np.ndarray
    source: str
    fmt: str
    unit: str | None = None
    fps: float | None = None
    up_axis: str | None = None
    first_frame: int = 0
    rig: str = ""
    parameters: dict[str, float] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    skeleton: Skeleton | None = None
    filled: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.positions.shape[0])

    def as_dict(self, scale: float = 1.0) -> dict[str, np.ndarray]:
        """Name → ``(F, 3)`` trajectory, multiplied by ``scale`` (e.g. mm per file unit)."""
        return {n: self.positions[:, i] * scale for i, n in enumerate(self.names)}
