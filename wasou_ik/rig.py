"""Rigs: the joint model a take is mapped onto.

A rig is a named tree of joints with a root, the joints that stay visible under the kimono
(the paper's J'), and the reference joint j_re onto which the suit pose is translated (§7.1).
Rigs are TOML files (see ``wasou_ik/data/rigs/paper25.toml``)::

    name = "paper25"
    root = "hip"
    reference = "head"
    visible = ["head", "right_wrist", "left_wrist", "right_ankle", "left_ankle"]
    [parents]
    hip = ""
    right_pelvis = "hip"
    ...

The joint order of a rig is the order of its ``[parents]`` table; parents come before children.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DEFAULT_RIG = "paper25"


@dataclass(frozen=True)
class Rig:
    """A joint tree with the kimono's visible joints and the alignment reference.

    Attributes
    ----------
    name:
        Rig name (``paper25`` for the paper's Table 1).
    joints:
        Joint names; every parent precedes its children.
    parents:
        Parent name of each joint, ``None`` for the root (same order as ``joints``).
    visible:
        Joints measurable under the kimono (J' ⊂ J).
    reference:
        Reference joint j_re ∈ J' for the rigid alignment of §7.1.
    source:
        File the rig was read from.
    """

    name: str
    joints: tuple[str, ...]
    parents: tuple[str | None, ...]
    visible: tuple[str, ...]
    reference: str
    source: str = ""

    def __post_init__(self) -> None:
        src = self.source or self.name
        if len(set(self.joints)) != len(self.joints):
            raise InputError(src, "parents", "duplicate joint names")
        roots = [j for j, p in zip(self.joints, self.parents) if p is None]
        if len(roots) != 1:
            raise InputError(src, "parents", f"exactly one root needed, found {roots or 'none'}")
        seen: set[str] = set()
        for j, p in zip(self.joints, self.parents):
            if p is not None and p not in seen:
                raise InputError(src, f"parents.{j}",
                                 f"parent {p!r} is unknown or listed after its child (cycles are not allowed)")
            seen.add(j)
        for j in self.visible:
            if j not in seen:
                raise InputError(src, "visible", f"{j!r} is not a joint of the rig")
        if self.reference not in self.visible:
            raise InputError(src, "reference", f"{self.reference!r} must be one of the visible joints {list(self.visible)}")

    @property
    def root(self) -> str:
        """The root joint (``hip`` on the paper's rig)."""
        return self.joints[self.parents.index(None)]

    @property
    def hidden(self) -> tuple[str, ...]:
        """Joints the kimono hides: J \\ J'."""
        return tuple(j for j in self.joints if j not in self.visible)

    def parent(self, joint: str) -> str | None:
        """Parent of ``joint`` (``None`` for the root)."""
        return self.parents[self.index(joint)]

    def children(self, joint: str) -> tuple[str, ...]:
        """Direct children of ``joint`` in rig order."""
        return tuple(j for j, p in zip(self.joints, self.parents) if p == joint)

    def index(self, joint: str) -> int:
        """Position of ``joint`` in :attr:`joints`."""
        try:
            return self.joints.index(joint)
        except ValueError:
            raise InputError(self.source or self.name, "joints",
                             f"no joint {joint!r} in rig {self.name}") from None

    @property
    def parent_indices(self) -> tuple[int, ...]:
        """Index of each joint's parent, ``-1`` for the root."""
        return tuple(-1 if p is None else self.joints.index(p) for p in self.parents)

    @property
    def bones(self) -> tuple[tuple[str, str], ...]:
        """``(parent, child)`` for every non-root joint, in rig order (a bone is keyed by its child)."""
        return tuple((p, j) for j, p in zip(self.joints, self.parents) if p is not None)

    @property
    def edges(self) -> tuple[tuple[int, int], ...]:
        """Bones as ``(parent_index, child_index)`` pairs (skeleton edges for drawing)."""
        idx = {j: i for i, j in enumerate(self.joints)}
        return tuple((idx[p], idx[c]) for p, c in self.bones)


def parse_rig(data: dict, source: str) -> Rig:
    """A :class:`Rig` from the parsed TOML table ``data``; errors name ``source`` and the key."""
    known = {"name", "root", "reference", "visible", "parents"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(source, unknown[0], f"unknown key; a rig file has {', '.join(sorted(known))}")
    for key in ("name", "parents", "visible", "reference"):
        if key not in data:
            raise InputError(source, key, "missing")
    parents_tab = data["parents"]
    if not isinstance(parents_tab, dict) or not parents_tab:
        raise InputError(source, "parents", "must be a table joint = \"parent\"")
    joints = tuple(str(j) for j in parents_tab)
    parents = tuple((str(p) or None) for p in parents_tab.values())
    rig = Rig(name=str(data["name"]), joints=joints, parents=parents,
              visible=tuple(str(v) for v in data["visible"]), reference=str(data["reference"]),
              source=source)
    if "root" in data and data["root"] != rig.root:
        raise InputError(source, "root", f"says {data['root']!r} but the tree's root is {rig.root!r}")
    return rig


def shipped_rigs() -> tuple[str, ...]:
    """Names of the rigs shipped with wasou-ik."""
    folder = resources.files("wasou_ik") / "data" / "rigs"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def load_rig(name_or_path: str | Path | None = None) -> Rig:
    """A shipped rig by name (default ``paper25``) or a rig TOML file by path."""
    if name_or_path is None:
        name_or_path = DEFAULT_RIG
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise InputError(path, "rig", "file not found")
        text = path.read_text(encoding="utf-8")
        source = str(path)
    else:
        name = str(name_or_path)
        res = resources.files("wasou_ik") / "data" / "rigs" / f"{name}.toml"
        if not res.is_file():
            raise InputError("--rig", "rig", f"unknown rig {name!r}; shipped: {', '.join(shipped_rigs())}, or give a .toml path")
        text = res.read_text(encoding="utf-8")
        source = f"rig:{name}"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "toml", str(exc)) from None
    return parse_rig(data, source)
