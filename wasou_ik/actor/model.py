"""The actor model: a rig, its URDF and the Pinocchio model built from it.

The configuration ``q`` (length ``nq``) is Pinocchio's: ``q[0:3]`` the root (hip) position in
metres, ``q[3:7]`` the root orientation as a unit quaternion in Pinocchio's ``(x, y, z, w)``
order, then one angle (radians) per revolute joint in the model's joint order. For the shipped
conventions those are, per rotating rig joint ``j``, ``θ_{j,x}, θ_{j,y}, θ_{j,z}`` (the paper's
eq. 23 vector θ). Joint positions leave the model in millimetres (:meth:`ActorModel.positions_mm`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..rig import Rig, load_rig
from ..units import m_to_mm, mm_to_m
from .urdf_loader import UrdfTree, build_pinocchio_model, check_against_rig, parse_urdf, read_urdf_text

#: Bound used for the root translation (metres) in :attr:`ActorModel.lower` / ``upper``.
ROOT_TRANSLATION_BOUND_M = 1.0e3


@dataclass(frozen=True)
class ActorModel:
    """A rig bound to a Pinocchio model.

    Attributes
    ----------
    rig:
        The rig whose joints the model exposes (positions come out in rig order).
    model:
        The Pinocchio model (metres), free-flyer root ``root_joint``.
    urdf_text, urdf_path:
        The URDF the model was built from (path ``None`` when built from text).
    tree:
        The parsed URDF tree.
    frame_ids:
        Pinocchio frame id (the BODY frame of the link) of each rig joint, in rig order.
    lower, upper:
        ``(nq,)`` bounds of ``q``: root translation ``±1000 m``, quaternion ``[-1, 1]``, URDF limits
        for the revolute joints.
    joint_q_index:
        ``{urdf_joint_name: index in q}`` for every one-dof joint.
    """

    rig: Rig
    model: pin.Model
    urdf_text: str
    urdf_path: Path | None
    tree: UrdfTree
    frame_ids: tuple[int, ...]
    lower: np.ndarray
    upper: np.ndarray
    joint_q_index: dict[str, int]
    data: pin.Data = field(repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        if self.data is None:
            object.__setattr__(self, "data", self.model.createData())

    @property
    def nq(self) -> int:
        """Size of the configuration vector."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Size of the tangent (velocity) vector: ``nq - 1`` with the free-flyer."""
        return int(self.model.nv)

    @property
    def n_joints(self) -> int:
        """Number of rig joints ``J``."""
        return len(self.rig.joints)

    def neutral(self) -> np.ndarray:
        """The rest configuration: root at the origin, identity orientation, all angles 0."""
        return np.array(pin.neutral(self.model))

    def with_root(self, q: np.ndarray, root_mm: np.ndarray, rotation: np.ndarray | None = None) -> np.ndarray:
        """``q`` with the root placed at ``root_mm`` (mm) and, if given, oriented by ``rotation`` (3x3)."""
        out = np.array(q, dtype=float)
        out[0:3] = mm_to_m(np.asarray(root_mm, dtype=float))
        if rotation is not None:
            out[3:7] = pin.Quaternion(np.asarray(rotation, dtype=float)).normalized().coeffs()
        return out

    def positions_mm(self, q: np.ndarray) -> np.ndarray:
        """``(J, 3)`` rig joint positions in millimetres for configuration ``q`` (eq. 22)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise InputError("q", "shape", f"expected ({self.nq},), got {q.shape}")
        pin.framesForwardKinematics(self.model, self.data, q)
        out = np.empty((self.n_joints, 3))
        for k, fid in enumerate(self.frame_ids):
            out[k] = self.data.oMf[fid].translation
        return m_to_mm(out)

    def q_index(self, urdf_joint: str) -> int:
        """Index in ``q`` of the one-dof URDF joint ``urdf_joint`` (e.g. ``right_knee_ry``)."""
        try:
            return self.joint_q_index[urdf_joint]
        except KeyError:
            raise InputError(self.urdf_path or "urdf", "joint", f"no one-dof joint {urdf_joint!r}") from None

    def bone_lengths_mm(self) -> dict[str, float]:
        """Length (mm) of every rig bone, keyed by the child joint (fixed by the model)."""
        p = self.positions_mm(self.neutral())
        idx = {j: k for k, j in enumerate(self.rig.joints)}
        return {c: float(np.linalg.norm(p[idx[c]] - p[idx[pa]])) for pa, c in self.rig.bones}


def load_actor(urdf: str | Path | None = None, rig: Rig | str | None = None, text: str | None = None) -> ActorModel:
    """Load an actor from a URDF file (default: the shipped ``actor25``) or from URDF ``text``.

    The URDF is parsed safely and checked against ``rig`` (default ``paper25``); every problem is an
    :class:`~wasou_ik.errors.InputError` naming the file, the element and what is wrong.
    """
    rig_obj = rig if isinstance(rig, Rig) else load_rig(rig)
    if text is None:
        path = Path(urdf) if urdf is not None else default_urdf_path()
        text = read_urdf_text(path)
        source = str(path)
    else:
        path = Path(urdf) if urdf is not None else None
        source = str(path) if path is not None else "urdf text"
    tree = parse_urdf(text, source)
    check_against_rig(tree, rig_obj, source)
    model = build_pinocchio_model(text, source, tree, rig_obj)
    frame_ids = []
    for j in rig_obj.joints:
        if not model.existFrame(j, pin.FrameType.BODY):
            raise InputError(source, f"link {j}", "Pinocchio has no body frame for this link")
        frame_ids.append(model.getFrameId(j, pin.FrameType.BODY))
    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    lower[0:3], upper[0:3] = -ROOT_TRANSLATION_BOUND_M, ROOT_TRANSLATION_BOUND_M
    lower[3:7], upper[3:7] = -1.0, 1.0
    q_index: dict[str, int] = {}
    for jid in range(2, model.njoints):
        if model.nqs[jid] == 1:
            q_index[model.names[jid]] = int(model.idx_qs[jid])
    return ActorModel(rig=rig_obj, model=model, urdf_text=text, urdf_path=path, tree=tree,
                      frame_ids=tuple(frame_ids), lower=lower, upper=upper, joint_q_index=q_index)


def default_urdf_path() -> Path:
    """Path of the shipped default actor ``actor25.urdf`` (inside the package)."""
    from importlib import resources
    return Path(str(resources.files("wasou_ik") / "data" / "urdf" / "actor25.urdf"))
