"""Synthetic suit takes made by the actor's own FK: a hidden ground truth for the actor tests."""

from __future__ import annotations

import numpy as np

from wasou_ik.actor import ActorModel
from wasou_ik.take import Take


def smooth_motion(actor: ActorModel, frames: int, seed: int = 0, amplitude: float = 0.6) -> np.ndarray:
    """``(F, nq)`` smooth random motion inside the joint limits, root walking along +x and turning."""
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(actor.lower[7:], -2.5), np.minimum(actor.upper[7:], 2.5)
    centre = rng.uniform(lo, hi) * 0.5
    phase = rng.uniform(0, 2 * np.pi, actor.nq - 7)
    speed = rng.uniform(0.02, 0.08, actor.nq - 7)
    qs = np.empty((frames, actor.nq))
    for n in range(frames):
        q = actor.neutral()
        q[7:] = np.clip(centre + amplitude * np.sin(speed * n + phase), lo, hi)
        yaw, tilt = 0.3 + 0.01 * n, 0.2 * np.sin(0.03 * n)
        axis = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
        q[3:6] = axis * np.sin(yaw / 2)
        q[6] = np.cos(yaw / 2)
        q[0:3] = [0.005 * n, 0.2, 0.95]
        qs[n] = q
    return qs


def take_from_motion(actor: ActorModel, qs: np.ndarray, fps: float = 120.0) -> Take:
    """The take whose joints are the actor's FK of ``qs`` (mm, Z up)."""
    pos = np.array([actor.positions_mm(q) for q in qs])
    return Take(joints=actor.rig.joints, positions=pos, fps=fps, source="synthetic FK take", rig=actor.rig.name)
