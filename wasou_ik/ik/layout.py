"""Where each degree of freedom of the actor sits in the configuration vector ``q``.

The actor (issue 3, ``skeleton_urdf/README.md``) is a Pinocchio model whose root is a free-flyer,
``q[0:3]`` translation in metres and ``q[3:7]`` the unit quaternion ``(x, y, z, w)``, followed by
revolute joints named ``<rig joint>_rx``, ``_ry``, ``_rz``. Three of them on one rig joint form the
intrinsic XYZ Euler rotation ``R_j = R_x(θ_{j,x}) R_y(θ_{j,y}) R_z(θ_{j,z})`` (eq. 20-23 of the
paper). This module reads that structure from the model once, so that the IK code never guesses
indices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class EulerTriplet:
    """The revolute joints of one rig joint.

    ``q_index[k]`` is the q index of the revolute about ``axes[k]``; ``axes`` is the order of
    the chain (parent side first), e.g. ``"xyz"`` for the intrinsic XYZ convention.
    """

    joint: str
    axes: str
    q_index: tuple[int, ...]


@dataclass(frozen=True)
class QLayout:
    """Free-flyer root + revolute chain layout of an actor's ``q``."""

    nq: int
    triplets: tuple[EulerTriplet, ...]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def n_rev(self) -> int:
        """Number of revolute coordinates ``nq − 7``."""
        return self.nq - 7

    def rev_joint_names(self) -> list[str]:
        """Rig joint owning each revolute coordinate (index ``k`` is ``q[7 + k]``)."""
        names = [""] * self.n_rev
        for t in self.triplets:
            for i in t.q_index:
                names[i - 7] = t.joint
        return names


def q_layout(model) -> QLayout:
    """Read the layout from a Pinocchio ``model`` (free-flyer root + named revolutes).

    Raises :class:`InputError` when the model does not have that shape.
    """
    names = list(model.names)
    if model.nq < 7 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise InputError("actor", "root", "the IK needs a free-flyer root joint (q[0:7])")
    groups: dict[str, list[tuple[str, int]]] = {}
    order: list[str] = []
    for jid in range(2, model.njoints):
        name = names[jid]
        short = model.joints[jid].shortname()
        if model.nqs[jid] != 1 or not short.startswith("JointModelR"):
            raise InputError("actor", name, f"unsupported joint type {short}; expected revolute")
        if len(name) < 4 or name[-3:-1] != "_r" or name[-1] not in _AXES:
            raise InputError("actor", name, "revolute joints must be named <joint>_rx/_ry/_rz")
        base = name[:-3]
        if base not in groups:
            groups[base] = []
            order.append(base)
        groups[base].append((name[-1], int(model.idx_qs[jid])))
    triplets = tuple(
        EulerTriplet(joint=b, axes="".join(a for a, _ in groups[b]), q_index=tuple(i for _, i in groups[b]))
        for b in order
    )
    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    return QLayout(nq=int(model.nq), triplets=triplets, lower=lower, upper=upper)
