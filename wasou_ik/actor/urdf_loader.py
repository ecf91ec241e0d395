"""Parse an untrusted URDF safely, check it against a rig, build the Pinocchio model.

A URDF is untrusted input: it is parsed with :mod:`xml.etree.ElementTree` only after the text was
checked to contain no document type declaration (so no entity can be defined or expanded: no
"billion laughs", no external entity pulling in local files) and no XInclude. Nothing the file
names (meshes, includes) is ever opened.

Checks, each an :class:`~wasou_ik.errors.InputError` naming the file, the element and the problem:

* the text is well-formed XML with a ``<robot>`` root;
* links and joints have unique names; each joint has one parent and one child link that exist;
* the links form a tree: no link is the child of two joints, there is exactly one root link, and
  following parents never loops (a cycle);
* numbers (origins, axes, limits) are finite; axes are non-zero; ``lower <= upper``;
  lengths are positive: geometry sizes (box, cylinder, sphere) must be > 0, a rig leaf bone (toe
  end, head top, a hand-less wrist) must have a length > 0 (a zero-length end bone carries no
  information), and the rig's bones must not all be zero;
* every rig joint is a link (extra links are allowed); the rig's root is the URDF's root link and
  each rig joint's nearest rig ancestor in the URDF tree is its rig parent.

The Pinocchio model is built with ``pin.buildModelFromXML(text, pin.JointModelFreeFlyer())``: the
root link (``hip``) becomes a free-flyer joint named ``root_joint``.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputError, RigMismatchError
from ..rig import Rig

#: Most links a URDF may have (a human skeleton has 25-100); beyond it the file is refused, so that
#: a 3000-link chain cannot exhaust the stack of the tree walks or of Pinocchio's builder.
MAX_LINKS = 500
#: Largest magnitude of an origin coordinate (metres): no bone of a person is longer.
MAX_ORIGIN_M = 10.0

_FORBIDDEN = re.compile(r"<!\s*(DOCTYPE|ENTITY)|xi:include|XInclude", re.IGNORECASE)


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of a URDF: name, type, parent/child link, origin (metres, radians)."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float


@dataclass(frozen=True)
class UrdfTree:
    """The kinematic tree of a URDF: links, joints, the root link."""

    name: str
    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]
    root: str

    def parent_joint(self, link: str) -> UrdfJoint | None:
        """The joint whose child is ``link`` (``None`` for the root)."""
        for j in self.joints:
            if j.child == link:
                return j
        return None


def _floats(text: str | None, n: int, source: str, field: str, default: tuple[float, ...]) -> tuple[float, ...]:
    if text is None:
        return default
    parts = text.split()
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise InputError(source, field, f"{text!r} is not {n} numbers") from None
    if len(vals) != n:
        raise InputError(source, field, f"{text!r} is not {n} numbers")
    if not all(math.isfinite(v) for v in vals):
        raise InputError(source, field, f"{text!r} is not finite")
    return vals


def parse_urdf(text: str, source: str = "urdf") -> UrdfTree:
    """Parse and check the URDF ``text`` (no entity expansion, no external files)."""
    if _FORBIDDEN.search(text):
        raise InputError(source, "xml", "DOCTYPE, ENTITY and XInclude are not allowed in a URDF (untrusted input)")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(source, "xml", f"does not parse: {exc}") from None
    if root.tag != "robot":
        raise InputError(source, "robot", f"root element is <{root.tag}>, expected <robot>")
    links: list[str] = []
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise InputError(source, "link", "a <link> has no name")
        if name in links:
            raise InputError(source, f"link {name}", "duplicate link name")
        links.append(name)
        for geom in el.iter("geometry"):
            for shape in geom:
                for attr in ("size", "length", "radius"):
                    if shape.get(attr) is None:
                        continue
                    vals = [float(v) for v in _floats(shape.get(attr), len(shape.get(attr).split()),
                                                      source, f"link {name}: {shape.tag} {attr}", ())]
                    if any(v <= 0 for v in vals):
                        raise InputError(source, f"link {name}: {shape.tag} {attr}",
                                         f"non-positive length {shape.get(attr)!r}")
    if not links:
        raise InputError(source, "link", "the URDF has no links")
    if len(links) > MAX_LINKS:
        raise InputError(source, "link", f"{len(links)} links; at most {MAX_LINKS} are accepted (a skeleton has "
                                         f"25-100)")
    link_set = set(links)
    joints: list[UrdfJoint] = []
    names: set[str] = set()
    for el in root.findall("joint"):
        name = el.get("name") or ""
        field = f"joint {name or '?'}"
        if not name:
            raise InputError(source, "joint", "a <joint> has no name")
        if name in names:
            raise InputError(source, field, "duplicate joint name")
        names.add(name)
        jtype = el.get("type") or ""
        p_el, c_el = el.find("parent"), el.find("child")
        if p_el is None or c_el is None:
            raise InputError(source, field, "needs a <parent link=...> and a <child link=...>")
        parent, child = p_el.get("link") or "", c_el.get("link") or ""
        for which, link in (("parent", parent), ("child", child)):
            if link not in link_set:
                raise InputError(source, f"{field}: {which}", f"link {link!r} is not defined")
        if parent == child:
            raise InputError(source, field, f"parent and child are the same link {parent!r} (a cycle)")
        o_el = el.find("origin")
        xyz = _floats(o_el.get("xyz") if o_el is not None else None, 3, source, f"{field}: origin xyz", (0.0, 0.0, 0.0))
        rpy = _floats(o_el.get("rpy") if o_el is not None else None, 3, source, f"{field}: origin rpy", (0.0, 0.0, 0.0))
        if max(abs(v) for v in xyz) > MAX_ORIGIN_M:
            raise InputError(source, f"{field}: origin xyz", f"{o_el.get('xyz')!r} is beyond ±{MAX_ORIGIN_M:g} m "
                                                              f"(a URDF is in metres)")
        a_el = el.find("axis")
        axis = _floats(a_el.get("xyz") if a_el is not None else None, 3, source, f"{field}: axis", (1.0, 0.0, 0.0))
        lower, upper = -math.inf, math.inf
        if jtype in ("revolute", "prismatic", "continuous"):
            if np.linalg.norm(axis) == 0:
                raise InputError(source, f"{field}: axis", "axis is zero")
        if jtype in ("revolute", "prismatic"):
            l_el = el.find("limit")
            if l_el is None:
                raise InputError(source, f"{field}: limit", f"a {jtype} joint needs <limit lower upper>")
            lower = _floats(l_el.get("lower"), 1, source, f"{field}: limit lower", (0.0,))[0]
            upper = _floats(l_el.get("upper"), 1, source, f"{field}: limit upper", (0.0,))[0]
            if lower > upper:
                raise InputError(source, f"{field}: limit", f"lower {lower} > upper {upper}")
        elif jtype not in ("fixed", "continuous", "floating", "planar"):
            raise InputError(source, field, f"unknown joint type {jtype!r}")
        joints.append(UrdfJoint(name, jtype, parent, child, xyz, rpy, axis, lower, upper))
    children = [j.child for j in joints]
    for c in set(children):
        if children.count(c) > 1:
            raise InputError(source, f"link {c}", "is the child of more than one joint (the links must form a tree)")
    roots = [l for l in links if l not in set(children)]
    if len(roots) != 1:
        raise InputError(source, "link", f"links must form one tree with a single root; roots found: {roots or 'none (a cycle)'}")
    parent_of = {j.child: j.parent for j in joints}
    for link in links:
        seen = {link}
        cur = link
        while cur in parent_of:
            cur = parent_of[cur]
            if cur in seen:
                raise InputError(source, f"link {link}", "following parent joints loops back (a cycle)")
            seen.add(cur)
    return UrdfTree(name=root.get("name") or "", links=tuple(links), joints=tuple(joints), root=roots[0])


def rig_offsets_m(tree: UrdfTree, rig: Rig) -> dict[str, np.ndarray]:
    """Rest offset (metres, in the world frame of the zero configuration) of every rig bone."""
    pos = link_rest_positions(tree)
    return {c: pos[c] - pos[p] for p, c in rig.bones}


def link_rest_positions(tree: UrdfTree) -> dict[str, np.ndarray]:
    """World position (metres) of every link at the zero configuration, root at the origin."""
    by_child = {j.child: j for j in tree.joints}
    out: dict[str, pin.SE3] = {tree.root: pin.SE3.Identity()}

    def place(link: str) -> None:  # iterative: a deep chain must not exhaust Python's stack
        chain = []
        while link not in out:
            chain.append(link)
            link = by_child[link].parent
        for child in reversed(chain):
            j = by_child[child]
            out[child] = out[j.parent] * pin.SE3(pin.rpy.rpyToMatrix(*j.rpy), np.array(j.xyz))

    for link in tree.links:
        place(link)
    return {k: np.array(v.translation) for k, v in out.items()}


def check_against_rig(tree: UrdfTree, rig: Rig, source: str = "urdf") -> None:
    """Raise :class:`RigMismatchError` unless the URDF's links cover ``rig`` with its topology."""
    have = set(tree.links)
    missing = [j for j in rig.joints if j not in have]
    if missing:
        raise RigMismatchError(source, "link", f"missing rig joints {missing} (rig {rig.name} needs links "
                                               f"named after all of {list(rig.joints)})")
    if tree.root != rig.root:
        raise RigMismatchError(source, "link", f"the root link is {tree.root!r}, the rig's root is {rig.root!r}")
    parent_of = {j.child: j.parent for j in tree.joints}
    rig_set = set(rig.joints)
    for joint, parent in zip(rig.joints, rig.parents):
        if parent is None:
            continue
        cur = parent_of[joint]
        while cur not in rig_set:
            cur = parent_of[cur]
        if cur != parent:
            raise RigMismatchError(source, f"link {joint}",
                                   f"hangs below rig joint {cur!r} in the URDF, the rig says its parent is {parent!r}")
    offsets = rig_offsets_m(tree, rig)
    lengths = {c: float(np.linalg.norm(v)) for c, v in offsets.items()}
    for child in (j for j in rig.joints if not rig.children(j)):
        if child in lengths and not lengths[child] > 0:
            raise InputError(source, f"link {child}", "non-positive length: the end bone "
                             f"{rig.parent(child)} -> {child} has length 0")
    if lengths and not max(lengths.values()) > 0:
        raise InputError(source, "joint", "non-positive lengths: every rig bone has length 0")


def build_pinocchio_model(text: str, source: str = "urdf", tree: UrdfTree | None = None,
                          rig: Rig | None = None) -> pin.Model:
    """The Pinocchio model of the URDF ``text`` with a free-flyer root (``root_joint``).

    Pinocchio's URDF parser visits the children of a link in the order of their joints' *names*,
    so the layout of ``q`` (and of every NLP built on it) would change when a rig is renamed. Given
    the parsed ``tree`` and the ``rig``, the joints are handed to Pinocchio in the rig's order
    instead (:func:`rig_joint_order`; their names restored afterwards): a renamed rig gets the same
    ``q`` layout, and so the same arithmetic, as the original.
    """
    renamed = {} if tree is None or rig is None else {
        j: f"{k:05d}.{j}" for k, j in enumerate(rig_joint_order(tree, rig))}  # names that sort in rig order
    if renamed:
        text = _with_joint_names(text, renamed)
    try:
        model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise InputError(source, "urdf", f"Pinocchio cannot build a model: {exc}") from None
    if renamed:
        original = {v: k for k, v in renamed.items()}
        for jid in range(model.njoints):
            model.names[jid] = original.get(model.names[jid], model.names[jid])
        for frame in model.frames:
            frame.name = original.get(frame.name, frame.name)
    return model


def rig_joint_order(tree: UrdfTree, rig: Rig) -> tuple[str, ...]:
    """The URDF's joint names in the rig's order.

    A joint's key is the smallest rig index among the rig links in its child's subtree (joints
    that lead to no rig link come after, in file order); ties keep file order. Siblings therefore
    come in the order of the rig joints they lead to, whatever their names.
    """
    index = {j: k for k, j in enumerate(rig.joints)}
    below: dict[str, list[str]] = {}
    for j in tree.joints:
        below.setdefault(j.parent, []).append(j.child)
    first: dict[str, float] = {}
    for link in reversed(_topological(tree.root, below)):
        first[link] = min([float(index.get(link, math.inf))] + [first[c] for c in below.get(link, ())])
    ranked = sorted(range(len(tree.joints)), key=lambda k: (first.get(tree.joints[k].child, math.inf), k))
    return tuple(tree.joints[k].name for k in ranked)


def _topological(root: str, below: dict[str, list[str]]) -> list[str]:
    """Links from ``root`` down, each before its children (iterative: deep chains are fine)."""
    out, stack = [], [root]
    while stack:
        link = stack.pop()
        out.append(link)
        stack.extend(below.get(link, ()))
    return out


def _with_joint_names(text: str, new: dict[str, str]) -> str:
    """``text`` with every joint renamed by ``new`` (mimic references too)."""
    root = ET.fromstring(text)  # already checked by parse_urdf (no DOCTYPE/entities)
    for el in root.findall("joint"):
        el.set("name", new[el.get("name")])
        mimic = el.find("mimic")
        if mimic is not None and mimic.get("joint") in new:
            mimic.set("joint", new[mimic.get("joint")])
    return ET.tostring(root, encoding="unicode")


def read_urdf_text(path: str | Path) -> str:
    """The text of a URDF file; :class:`InputError` when it cannot be read."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "urdf", "file not found")
    try:
        return p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(p, "urdf", f"cannot read: {exc}") from None
