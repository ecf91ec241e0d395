"""Standard joint sets (COCO-17, Human3.6M-17, the paper's 25) built from the rig's joints.

A joint set is data: ``wasou_ik/data/joint_sets/<name>.toml`` (or a TOML file of your own) lists
its joints in order, each with its OKS sigma and how it is made from the rig. Joint ``k`` is an
affine combination of rig joints, optionally moved in the head frame:

.. math::

    Y_k = \\sum_j w_{kj} X_j + h\\,(o_1 \\hat l + o_2 \\hat f + o_3 \\hat u),
    \\qquad \\sum_j w_{kj} = 1,

with the head length :math:`h = \\|X_{head\\_top} - X_{head}\\|`, up :math:`\\hat u` along
``head → head_top``, left :math:`\\hat l` the direction ``right_shoulder → left_shoulder`` made
orthogonal to :math:`\\hat u`, and forward :math:`\\hat f = \\hat l \\times \\hat u` (so the
head's facing is the shoulders': head yaw is not measured on the rig). Every joint that is not a
rig joint itself carries an ``approximated`` note saying how far it is from the set's definition.

The ``from`` tables name the joints of one rig (the file's ``rig``, ``paper25`` for the shipped
sets). On another rig the names are carried over by anatomical role (:meth:`JointSet.on_rig`,
:func:`wasou_ik.roles.role_joints`: hip socket, knee, ankle, shoulder, elbow, wrist, root, head,
crown, neck, upper chest, found from the rig's tree, never from its names), and the set says so
(:attr:`JointSet.mapped`, in ``keypoint_meta.json`` and the log). A joint whose rig joints are
still absent (a role the rig lacks, or ``from`` left out) is **masked**: ``mask[k] = False``, never
labelled (COCO ``v = 0``, 3D ``null``). Its label is NaN in every frame.

Flip pairs come from the names (``left_*`` ↔ ``right_*``); skeleton links from ``links`` (names)
or the rig's bones (``links = "rig"``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..data_files import TableKind, read_table, shipped
from ..errors import InputError
from ..rig import Rig
from ..sides import lateral_pairs


#: The joint sets every camera export writes (the rig's own first).
STANDARD_SETS = ("coco17", "h36m17")
_FRAME_JOINTS = ("head", "head_top", "left_shoulder", "right_shoulder")


@dataclass(frozen=True)
class SetJoint:
    """One joint of a set: name, OKS sigma, rig weights, head-frame offset, notes."""

    name: str
    sigma: float
    weights: tuple[tuple[str, float], ...]
    offset: tuple[float, float, float] | None = None
    approximated: str = ""
    sigma_note: str = ""


@dataclass(frozen=True)
class JointSet:
    """An ordered joint set (see the module docstring).

    Attributes
    ----------
    name, title:
        Short name (``coco17``) and a readable title.
    joints:
        The set's joints in order.
    links:
        Skeleton links as 0-based index pairs (empty: use the rig's bones).
    sigma_source:
        Where the sigmas come from.
    source:
        File read.
    rig:
        The rig whose joint names the set's ``from`` tables use (the file's ``rig``; ``""``: any).
    frame_joints:
        The rig joints of the head frame: head, head top, left and right shoulder.
    mapped:
        ``""``, or how the set's names were carried onto another rig by body role
        (:meth:`on_rig`).
    """

    name: str
    title: str
    joints: tuple[SetJoint, ...]
    links: tuple[tuple[int, int], ...]
    sigma_source: str
    uses_rig_links: bool = False
    source: str = ""
    rig: str = ""
    frame_joints: tuple[str, str, str, str] = _FRAME_JOINTS
    mapped: str = ""

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in order."""
        return tuple(j.name for j in self.joints)

    @property
    def sigmas(self) -> np.ndarray:
        """``(K,)`` OKS sigmas."""
        return np.array([j.sigma for j in self.joints], float)

    @property
    def flip_pairs(self) -> tuple[tuple[int, int], ...]:
        """``(left, right)`` index pairs of mirror joints (:func:`wasou_ik.sides.lateral_pairs`)."""
        idx = {n: i for i, n in enumerate(self.names)}
        return tuple((idx[a], idx[b]) for a, b in lateral_pairs(self.names))

    def swap(self, name: str) -> str:
        """The mirror joint's name (``""`` when the joint is on the midline)."""
        for a, b in self.flip_pairs:
            if self.names[a] == name:
                return self.names[b]
            if self.names[b] == name:
                return self.names[a]
        return ""

    def links_for(self, rig: Rig) -> tuple[tuple[int, int], ...]:
        """The set's links, or the rig's bones mapped to set indices (``links = "rig"``)."""
        if not self.uses_rig_links:
            return self.links
        idx = {n: i for i, n in enumerate(self.names)}
        return tuple((idx[p], idx[c]) for p, c in rig.bones if p in idx and c in idx)

    def mask(self, joints: tuple[str, ...]) -> np.ndarray:
        """``(K,)`` bool: the joint can be made from ``joints`` (rig joint names present)."""
        have = set(joints)
        out = []
        for j in self.joints:
            need = {n for n, _w in j.weights} | (set(self.frame_joints) if j.offset is not None else set())
            out.append(bool(j.weights) and need <= have)
        return np.array(out, bool)

    def positions(self, joints: tuple[str, ...], positions_mm: np.ndarray) -> np.ndarray:
        """``(..., K, 3)`` set positions (mm) from ``(..., J, 3)`` rig positions named ``joints``.

        Masked joints and joints with a missing (NaN) input are NaN.
        """
        x = np.asarray(positions_mm, float)
        col = {n: i for i, n in enumerate(joints)}
        out = np.full(x.shape[:-2] + (len(self.joints), 3), np.nan)
        ok = self.mask(joints)
        frame = _head_frame(x, col, self.frame_joints) if any(j.offset is not None for j, m in zip(self.joints, ok) if m) else None
        for k, (j, m) in enumerate(zip(self.joints, ok)):
            if not m:
                continue
            y = sum(w * x[..., col[n], :] for n, w in j.weights)
            if j.offset is not None:
                left, fwd, up, h = frame
                o = j.offset
                y = y + h[..., None] * (o[0] * left + o[1] * fwd + o[2] * up)
            out[..., k, :] = y
        return out

    def on_rig(self, rig: Rig) -> "JointSet":
        """The set made from ``rig``'s joints: itself when ``rig`` has the joint names the set
        uses (or the set names no rig), otherwise its names carried over by anatomical role
        (:func:`wasou_ik.roles.role_joints` of the set's rig and of ``rig``: the set's
        ``left_knee`` becomes the joint at the middle of ``rig``'s left leg), with :attr:`mapped`
        saying so. A name whose role ``rig`` lacks stays as it is, so its set joints are masked."""
        from ..rig import load_rig
        from ..roles import role_joints

        used = {n for j in self.joints for n, _w in j.weights} | set(self.frame_joints)
        if not self.rig or self.rig == rig.name or used <= set(rig.joints):
            return self
        src = {name: key for key, name in role_joints(load_rig(self.rig)).items()}
        dst = role_joints(rig)
        to = {n: dst[src[n]] for n in used if n in src and src[n] in dst}
        if not to:
            return self

        def tr(n: str) -> str:
            return to.get(n, n)

        joints = tuple(replace(j, weights=tuple((tr(n), w) for n, w in j.weights)) for j in self.joints)
        pairs = ", ".join(f"{a} -> {b}" for a, b in sorted(to.items()) if a != b)
        lost = sorted(n for n in used if n not in to)
        note = (f"{self.name}: {self.rig} joint names carried onto rig {rig.name} by body role ({pairs})"
                + (f"; no such role on {rig.name}: {', '.join(lost)} (those set joints are masked)" if lost else ""))
        return replace(self, joints=joints, frame_joints=tuple(tr(n) for n in self.frame_joints), rig=rig.name,
                       mapped=note)

    def contributors(self, joints: tuple[str, ...]) -> list[list[int]]:
        """For each set joint, the columns of ``joints`` with non-zero weight (empty when masked)."""
        col = {n: i for i, n in enumerate(joints)}
        ok = self.mask(joints)
        return [[col[n] for n, w in j.weights if w != 0] if m else [] for j, m in zip(self.joints, ok)]


def _unit(v: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _head_frame(x: np.ndarray, col: dict[str, int],
                names: tuple[str, str, str, str] = _FRAME_JOINTS) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Left, forward, up unit vectors and head length (see the module docstring); ``names``: the
    rig's head, head top, left and right shoulder."""
    head_j, top_j, left_j, right_j = names
    head, top = x[..., col[head_j], :], x[..., col[top_j], :]
    h = np.linalg.norm(top - head, axis=-1)
    up = _unit(top - head)
    lat = x[..., col[left_j], :] - x[..., col[right_j], :]
    left = _unit(lat - np.sum(lat * up, axis=-1, keepdims=True) * up)
    fwd = np.cross(left, up)
    return left, fwd, up, h


def _parse(data: dict, source: str) -> JointSet:
    for key in ("name", "joint"):
        if key not in data:
            raise InputError(source, key, "missing")
    joints = []
    for i, t in enumerate(data["joint"]):
        where = f"joint[{i}]"
        if "name" not in t or "sigma" not in t:
            raise InputError(source, where, "needs name and sigma")
        sigma = float(t["sigma"])
        if not sigma > 0:
            raise InputError(source, f"{where}.sigma", f"must be positive, got {sigma}")
        weights = tuple((str(k), float(v)) for k, v in dict(t.get("from", {})).items())
        if weights and abs(sum(w for _n, w in weights) - 1.0) > 1e-9:
            raise InputError(source, f"{where}.from", "weights must sum to 1 (an affine combination)")
        off = t.get("offset")
        if off is not None and len(off) != 3:
            raise InputError(source, f"{where}.offset", "must be [left, forward, up] in head lengths")
        joints.append(SetJoint(str(t["name"]), sigma, weights, tuple(float(v) for v in off) if off is not None else None,
                               str(t.get("approximated", "")), str(t.get("sigma_note", ""))))
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        raise InputError(source, "joint", "duplicate joint names")
    raw = data.get("links", "rig")
    links: list[tuple[int, int]] = []
    if raw != "rig":
        for a, b in raw:
            if a not in names or b not in names:
                raise InputError(source, "links", f"link {a!r}-{b!r} names a joint the set does not have")
            links.append((names.index(a), names.index(b)))
    return JointSet(str(data["name"]), str(data.get("title", data["name"])), tuple(joints), tuple(links),
                    str(data.get("sigma_source", "")), uses_rig_links=raw == "rig", source=source,
                    rig=str(data.get("rig", "")))


#: How joint-set tables are found and named in errors (:mod:`wasou_ik.data_files`).
JOINT_SET_TABLES = TableKind(folder="joint_sets", prefix="joint_set", field="joint_set", what="joint set",
                             unknown_source="joint_set", unknown_field="name")


def shipped_joint_sets() -> tuple[str, ...]:
    """Names of the joint sets shipped with wasou-ik."""
    return shipped(JOINT_SET_TABLES)


def load_joint_set(name_or_path: str | Path) -> JointSet:
    """A shipped joint set by name (``coco17``, ``h36m17``, ``paper25``) or a TOML file by path."""
    data, source = read_table(name_or_path, JOINT_SET_TABLES)
    return _parse(data, source)


def rig_joint_set(rig: Rig) -> JointSet:
    """The rig's own joints as a set: the shipped one when its joints are the rig's (``paper25``),
    otherwise every rig joint with COCO's hip sigma 0.107 (a conservative width; say so)."""
    try:
        js = load_joint_set(rig.name)
        if js.names == rig.joints:
            return js
    except InputError:
        pass
    joints = tuple(SetJoint(j, 0.107, ((j, 1.0),), sigma_note="no published sigma: COCO's widest limb value")
                   for j in rig.joints)
    return JointSet(rig.name, f"rig {rig.name}", joints, (), "COCO hip value 0.107 for every joint (chosen)",
                    uses_rig_links=True, source=rig.source)
