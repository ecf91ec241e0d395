"""Shared helpers of the matching tests: real visible-joint trajectories and known time warps."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

VISIBLE = ("head", "right_wrist", "left_wrist", "right_ankle", "left_ankle")
RATE = 60000 / 1001  # 59.94 fps, the paper's matching rate


@lru_cache(maxsize=8)
def real_visible(path: str, start: int = 0, stop: int | None = None) -> np.ndarray:
    """Visible joints of a shared BVH take on rig paper25 at 59.94 fps, rows ``start:stop`` (mm)."""
    from wasou_ik.io import load_take

    take = load_take(Path(path), rig="paper25").resample(RATE).select(list(VISIBLE))
    pos = np.array(take.positions[start:stop])
    pos.setflags(write=False)
    return pos


@lru_cache(maxsize=4)
def real_visible_native(path: str, start: int = 0, stop: int | None = None) -> tuple[np.ndarray, float]:
    """Visible joints of a shared BVH take on rig paper25 at the file's own rate, rows ``start:stop`` (mm)."""
    from wasou_ik.io import load_take

    take = load_take(Path(path), rig="paper25").select(list(VISIBLE))
    pos = np.array(take.positions[start:stop])
    pos.setflags(write=False)
    return pos, float(take.fps)


@lru_cache(maxsize=4)
def real_all(path: str, start: int = 0, stop: int | None = None) -> tuple[np.ndarray, tuple[str, ...]]:
    """All joints of a shared BVH take on rig paper25 at 59.94 fps, rows ``start:stop`` (mm), and their names."""
    from wasou_ik.io import load_take

    take = load_take(Path(path), rig="paper25").resample(RATE)
    pos = np.array(take.positions[start:stop])
    pos.setflags(write=False)
    return pos, tuple(take.joints)
