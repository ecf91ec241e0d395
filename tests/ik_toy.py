"""Test helpers for the IK tests: an actor on the paper25 rig, its CasADi FK, smooth motions.

The actor comes from the actor package (``wasou_ik.actor``: URDF writer with the typical adult
bone offsets, ``load_actor``, ``casadi_fk``); the motions are the hidden ground truth of the tests.
Random draws go to the angles by joint name (:func:`by_name`), not by their index in ``q``, so a
motion does not change when the actor lays out ``q`` in another order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wasou_ik.rig import Rig, load_rig


def make_actor(rig: Rig | None = None, offsets_mm: dict | None = None):
    """``(actor, fk)``: the default actor on the paper25 rig (or given bone offsets) and its CasADi FK."""
    from wasou_ik.actor import load_actor
    from wasou_ik.actor.casadi_fk import casadi_fk
    from wasou_ik.actor.template import typical_offsets_mm
    from wasou_ik.actor.urdf_writer import urdf_text

    rig = rig or load_rig("paper25")
    text = urdf_text(rig, offsets_mm or typical_offsets_mm(rig))
    actor = load_actor(rig=rig, text=text)
    return actor, casadi_fk(actor)


@dataclass(frozen=True)
class ToyTake:
    """The toy actor moving: ``q`` ``(n, nq)``, its joint positions ``x`` ``(n, J, 3)`` mm, and the
    rig's visible / hidden joint columns of ``x``."""

    actor: object
    fk: object
    rig: Rig
    layout: object
    q: np.ndarray
    x: np.ndarray
    vis: list[int]
    hid: list[int]


def toy_take(n: int, seed: int, fps: float = 60.0) -> ToyTake:
    """The default actor (:func:`make_actor`) on an ``n``-frame :func:`smooth_motion` drawn from ``seed``."""
    from wasou_ik.ik.kinematics import batch_positions_mm
    from wasou_ik.ik.layout import q_layout

    actor, fk = make_actor()
    rig = actor.rig
    q = smooth_motion(actor.model, n, np.random.default_rng(seed), fps=fps)
    return ToyTake(actor=actor, fk=fk, rig=rig, layout=q_layout(actor.model), q=q, x=batch_positions_mm(fk, q),
                   vis=[rig.joints.index(j) for j in rig.visible],
                   hid=[rig.joints.index(j) for j in rig.joints if j not in rig.visible])


def by_name(model, draws: np.ndarray) -> np.ndarray:
    """``draws`` (last axis: one value per revolute angle, in a walk of the joint tree that visits
    siblings by name) rearranged into the model's ``q[7:]`` order."""
    names, parents = list(model.names), list(model.parents)
    children = {j: sorted((k for k in range(2, model.njoints) if parents[k] == j), key=lambda k: names[k])
                for j in range(model.njoints)}
    walk, stack = [], [1]
    while stack:
        j = stack.pop()
        if j > 1:
            walk.append(int(model.idx_qs[j]) - 7)
        stack.extend(reversed(children[j]))
    out = np.empty_like(np.asarray(draws, dtype=float))
    out[..., walk] = draws
    return out


def smooth_motion(model, n: int, rng: np.random.Generator, fps: float = 60.0, amp: float = 0.4,
                  speed: float = 1.0) -> np.ndarray:
    """``(n, nq)`` a smooth random motion: every angle a sum of two sinusoids, the root walking along x."""
    t = np.arange(n) / fps * speed
    nr = model.nq - 7
    f1, f2 = by_name(model, rng.uniform(0.3, 1.2, nr)), by_name(model, rng.uniform(1.0, 2.5, nr))
    ph1, ph2 = by_name(model, rng.uniform(0, 2 * np.pi, nr)), by_name(model, rng.uniform(0, 2 * np.pi, nr))
    a0 = by_name(model, rng.normal(0, 0.2, nr))
    q = np.zeros((n, model.nq))
    q[:, 7:] = a0 + amp * (0.7 * np.sin(2 * np.pi * f1 * t[:, None] + ph1) + 0.3 * np.sin(2 * np.pi * f2 * t[:, None] + ph2))
    lo, hi = np.array(model.lowerPositionLimit)[7:], np.array(model.upperPositionLimit)[7:]
    q[:, 7:] = np.clip(q[:, 7:], lo + 1e-3, hi - 1e-3)
    q[:, 0] = 0.8 * t
    q[:, 2] = 1.0 + 0.02 * np.sin(2 * np.pi * 1.5 * t)
    yaw = 0.3 * np.sin(2 * np.pi * 0.2 * t)
    q[:, 5] = np.sin(yaw / 2)
    q[:, 6] = np.cos(yaw / 2)
    return q


def random_q(model, rng: np.random.Generator, scale: float = 0.3) -> np.ndarray:
    """A configuration near the rest pose (angles ~ N(0, scale²)), within the joint limits."""
    q = np.zeros(model.nq)
    q[0:3] = rng.normal(0, 0.3, 3) + np.array([0, 0, 1.0])
    ax = rng.normal(0, 1, 3)
    ax /= np.linalg.norm(ax)
    ang = rng.normal(0, 0.5)
    q[3:6] = np.sin(ang / 2) * ax
    q[6] = np.cos(ang / 2)
    q[7:] = by_name(model, rng.normal(0, scale, model.nq - 7))
    lo, hi = np.array(model.lowerPositionLimit)[7:], np.array(model.upperPositionLimit)[7:]
    q[7:] = np.clip(q[7:], lo + 1e-3, hi - 1e-3)
    return q
