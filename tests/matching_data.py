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


def small_copy(suit: np.ndarray, head: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A ±20 % warped copy of ``suit`` ``(N, J, 3)`` (2 mm noise) split about the copy's mean posture seen
    from joint ``head``: returns the warp ``w``, ``base`` and ``dev`` such that the copy at amplitude ``f``
    is ``base + f · dev`` (``f = 1``: the warped copy itself; small ``f``: every joint drawn towards
    the take's mean head-relative posture, the head's path unchanged)."""
    from matching.warp import smooth_warp, warp_take

    w = smooth_warp(len(suit), amplitude=0.2, period=150.0, phase=0.5)
    kim = warp_take(suit, w, noise_mm=2.0, drop=0.0, rng=np.random.default_rng(seed))
    rel = kim - kim[:, head:head + 1]
    mean = rel.mean(axis=0)
    return w, kim[:, head:head + 1] + mean, rel - mean
