"""Body roles of a rig's joints (legs, arms, their hip socket, knee, ankle, shoulder, elbow, wrist),
found from the rig itself, never from joint names: the one home of "which joint is the knee".

Users swap in a rig for another actor or studio, so code that needs an anatomical joint asks this
module instead of naming a ``paper25`` joint. The roles come from what every rig states:

* the **left/right pairs** (:meth:`wasou_ik.rig.Rig.lateral_pairs`: the rig's ``[sides]`` table,
  then the name rule of :mod:`wasou_ik.sides`);
* the **visible joints** ``J'`` and the **reference** ``j_re`` (paper §7.1, §8.1): under the kimono
  the hands and feet stay visible, so the visible left/right pairs other than the reference are the
  ends of the limbs (wrists and ankles on ``paper25``);
* the **feet** entry (the IK's re-orientation joints), when the rig has one;
* the **tree**.

**Legs and arms.** For a visible pair ``(l, r)`` let ``b(l, r) = depth(lca(l, j_re))``, the depth
of the joint where the pair's path meets the reference's (the root, depth 0, for the legs of a
humanoid whose reference is the head; the chest for its arms). The legs are the ``feet`` pair when
the rig names one, else the visible pair with the smallest ``b``; the arms are the pair, among the
others, with the largest ``b`` (greater than the legs'). Ties go to the pair whose ends are deepest
in the tree (wrists before elbows).

**Along a limb**, from its end up the tree: ``middle = parent(end)`` (knee, elbow), ``top =
parent(middle)`` (the hip socket, ``paper25``'s ``*_pelvis``; the shoulder), so a clavicle or a
pelvis joint above ``top`` changes nothing. ``top`` must lie on the limb's own side (below the
joint where the two limbs branch); a rig with fewer joints has no such limb.

**Body segments** (:meth:`BodyRoles.bone_roles`; a bone is keyed, as bones are, by its child
joint). With ``B_l = lca(top_l, top_r)`` where the legs branch and ``B_a`` where the arms branch:

* legs: the bones from ``B_l`` down to ``top`` are the **pelvis** (hip socket), ``top → middle``
  the **femur**, ``middle → end`` the **tibia**; below the end the first bone is the **foot**, the
  others **toe**;
* the bones from the root up to ``B_a`` are the **spine**;
* arms: the bones from ``B_a`` to ``top`` are the **clavicle** (shoulder girdle), ``top → middle``
  the **upper arm**, ``middle → end`` the **forearm**, below the end the **hand**;
* from ``B_a`` to the reference: the **neck**, the last bone (ending at the reference) the
  **head**, the bones below the reference the **crown**.

On ``paper25``: pelvis ``*_pelvis``, femur ``*_knee``, tibia ``*_ankle``, foot ``*_toe_base``,
toe ``*_toe_end``, spine ``lower/middle/upper_spine``, clavicle ``*_clavicle, *_shoulder``,
upper arm ``*_elbow``, forearm ``*_wrist``, neck ``neck``, head ``head``, crown ``head_top``.

When a role cannot be found the rig's :class:`BodyRoles` says what is missing and why;
:func:`body_roles` logs it as one warning line per rig (the checks and drawings that need the role
then skip it rather than guess).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import lru_cache

from .rig import Rig

log = logging.getLogger(__name__)

#: Names of the body segments (:meth:`BodyRoles.bone_roles`, module docstring).
PELVIS, FEMUR, TIBIA, FOOT, TOE = "pelvis", "femur", "tibia", "foot", "toe"
SPINE, CLAVICLE, UPPER_ARM, FOREARM, HAND = "spine", "clavicle", "upper_arm", "forearm", "hand"
NECK, HEAD, CROWN = "neck", "head", "crown"


@dataclass(frozen=True)
class Limb:
    """An arm or a leg, from its end up the tree: ``top → middle → end`` (hip socket → knee → ankle,
    shoulder → elbow → wrist)."""

    top: str
    middle: str
    end: str


@dataclass(frozen=True)
class BodyRoles:
    """The limbs of a rig (module docstring).

    Attributes
    ----------
    rig:
        The rig's name.
    source:
        The rig's file.
    legs:
        ``(left, right)`` legs, or ``None`` when they cannot be found.
    arms:
        ``(left, right)`` arms, or ``None``.
    missing:
        One phrase per role that cannot be found, with the reason (empty when every role is found).
    segments:
        ``(child joint, segment)`` of every bone with a segment (module docstring), in rig order.
    """

    rig: str
    source: str
    legs: tuple[Limb, Limb] | None
    arms: tuple[Limb, Limb] | None
    missing: tuple[str, ...] = ()
    segments: tuple[tuple[str, str], ...] = ()

    def bone_roles(self) -> dict[str, str]:
        """Segment of each bone that has one, keyed by its child joint (``{"left_knee": "femur",
        ...}`` on ``paper25``; module docstring); bones of neither limbs, spine nor head are absent."""
        return dict(self.segments)

    def femurs(self) -> tuple[tuple[str, str], ...]:
        """``(hip socket, knee)`` of each leg (empty without legs)."""
        return tuple((leg.top, leg.middle) for leg in self.legs or ())

    def across(self) -> tuple[tuple[str, str], ...]:
        """``(left, right)`` joint pairs across the body, upper first: the shoulders, then the hip
        sockets (the body's lateral axis for drawings); those found."""
        return tuple((limbs[0].top, limbs[1].top) for limbs in (self.arms, self.legs) if limbs is not None)

    def warning(self) -> str | None:
        """One line naming the rig and the roles not found, or ``None``."""
        if not self.missing:
            return None
        return (f"rig {self.rig} ({self.source or self.rig}): cannot find {'; '.join(self.missing)}; the checks "
                "and drawings that need them are skipped (state the sides in [sides] or the feet in feet = [...], "
                "see wasou_ik/rig.py)")


def _ancestors(rig: Rig, joint: str) -> list[str]:
    """``joint`` and its ancestors up to the root, in that order."""
    out = [joint]
    while (p := rig.parent(out[-1])) is not None:
        out.append(p)
    return out


def _lca_depth(rig: Rig, a: str, b: str) -> int:
    """Depth (root 0) of the lowest common ancestor of ``a`` and ``b``."""
    return len(_ancestors(rig, _lca(rig, a, b))) - 1


def _below(rig: Rig, joint: str) -> list[str]:
    """Every descendant of ``joint`` (not itself), in rig order."""
    return [j for j in rig.joints if j != joint and joint in _ancestors(rig, j)]


def _between(rig: Rig, upper: str, lower: str) -> list[str]:
    """The joints on the path from ``upper`` (excluded) down to its descendant ``lower`` (included)."""
    path = _ancestors(rig, lower)
    return path[:path.index(upper)][::-1]


def _lca(rig: Rig, a: str, b: str) -> str:
    up = set(_ancestors(rig, b))
    return next(j for j in _ancestors(rig, a) if j in up)


def _segments(rig: Rig, legs: tuple[Limb, Limb] | None,
              arms: tuple[Limb, Limb] | None) -> tuple[tuple[str, str], ...]:
    """``(child joint, segment)`` of the bones (module docstring), in rig order."""
    seg: dict[str, str] = {}
    if legs is not None:
        branch = _lca(rig, legs[0].top, legs[1].top)
        for leg in legs:
            seg.update({j: PELVIS for j in _between(rig, branch, leg.top)})
            seg[leg.middle], seg[leg.end] = FEMUR, TIBIA
            seg.update({j: FOOT if rig.parent(j) == leg.end else TOE for j in _below(rig, leg.end)})
    if arms is not None:
        branch = _lca(rig, arms[0].top, arms[1].top)
        seg.update({j: SPINE for j in _between(rig, rig.root, branch) if j not in seg})
        for arm in arms:
            seg.update({j: CLAVICLE for j in _between(rig, branch, arm.top)})
            seg[arm.middle], seg[arm.end] = UPPER_ARM, FOREARM
            seg.update({j: HAND for j in _below(rig, arm.end)})
        if branch in _ancestors(rig, rig.reference)[1:]:
            seg.update({j: NECK for j in _between(rig, branch, rig.reference) if j not in seg})
            seg[rig.reference] = HEAD
            seg.update({j: CROWN for j in _below(rig, rig.reference)})
    return tuple((j, seg[j]) for j in rig.joints if j in seg)


def _limb_pair(rig: Rig, pair: tuple[str, str], what: str) -> tuple[tuple[Limb, Limb] | None, str | None]:
    """The two limbs ending at ``pair`` (module docstring), or ``None`` and the reason."""
    limbs = []
    other = {pair[0]: pair[1], pair[1]: pair[0]}
    for end in pair:
        middle = rig.parent(end)
        top = rig.parent(middle) if middle is not None else None
        if middle is None or top is None or top in _ancestors(rig, other[end]):
            return None, (f"{what} (top -> middle -> {end}): fewer than two joints above {end} on its own side "
                          "of the body")
        limbs.append(Limb(top, middle, end))
    return (limbs[0], limbs[1]), None


def find_roles(rig: Rig) -> BodyRoles:
    """The limbs of ``rig`` (module docstring), without logging."""
    ends = [v for v in rig.visible if v != rig.reference]
    pairs = list(rig.lateral_pairs(ends))
    missing: list[str] = []
    legs_pair: tuple[str, str] | None = None
    arms_pair: tuple[str, str] | None = None

    def key(p: tuple[str, str]) -> tuple[int, int]:
        return _lca_depth(rig, p[0], rig.reference), len(_ancestors(rig, p[0]))

    if rig.feet is not None:
        legs_pair = next((p for p in pairs if set(p) == set(rig.feet)), None)
        if legs_pair is None:
            missing.append(f"legs: the feet {list(rig.feet)} are not a left/right pair")
    elif len(pairs) >= 2:
        low = min(key(p)[0] for p in pairs)
        legs_pair = max((p for p in pairs if key(p)[0] == low), key=lambda p: key(p)[1])
    else:
        missing.append(f"legs: {len(pairs)} left/right pair(s) among the visible joints {ends} and no feet entry "
                       "(two pairs needed to tell legs from arms)")
    if legs_pair is not None:
        above = [p for p in pairs if p != legs_pair and key(p)[0] > key(legs_pair)[0]]
        if above:
            arms_pair = max(above, key=key)
        else:
            missing.append(f"arms: no visible left/right pair besides the legs {list(legs_pair)} branching nearer "
                           f"the reference {rig.reference}")
    else:
        missing.append("arms: cannot be told from the legs")
    legs = arms = None
    if legs_pair is not None:
        legs, why = _limb_pair(rig, legs_pair, "legs")
        if why:
            missing.append(why)
    if arms_pair is not None:
        arms, why = _limb_pair(rig, arms_pair, "arms")
        if why:
            missing.append(why)
    return BodyRoles(rig=rig.name, source=rig.source, legs=legs, arms=arms, missing=tuple(missing),
                     segments=_segments(rig, legs, arms))


def role_joints(rig: Rig, roles: BodyRoles | None = None) -> dict[str, str]:
    """The rig's joint of each anatomical role found (module docstring), keyed by a name that is
    the same on every rig: ``root``, ``reference`` (the head), ``crown`` (the first joint below the
    reference), ``neck`` (the reference's parent, when it lies above the arms' branch),
    ``arm_branch`` (where the arms branch, the upper chest), and ``{left,right}_{leg,arm}_{top,
    middle,end}`` (hip socket, knee, ankle; shoulder, elbow, wrist). Two rigs' joints of one key are
    the same body point, so a table written for one rig's names can be read on another's
    (:meth:`wasou_ik.camera.joint_sets.JointSet.on_rig`)."""
    roles = roles if roles is not None else body_roles(rig)
    out = {"root": rig.root, "reference": rig.reference}
    below = [j for j in rig.joints if rig.parent(j) == rig.reference]
    if below:
        out["crown"] = below[0]
    for kind, limbs in (("leg", roles.legs), ("arm", roles.arms)):
        if limbs is None:
            continue
        for side, limb in zip(("left", "right"), limbs):
            out.update({f"{side}_{kind}_top": limb.top, f"{side}_{kind}_middle": limb.middle,
                        f"{side}_{kind}_end": limb.end})
    if roles.arms is not None:
        branch = _lca(rig, roles.arms[0].top, roles.arms[1].top)
        out["arm_branch"] = branch
        neck = rig.parent(rig.reference)
        if neck is not None and neck != branch and branch in _ancestors(rig, neck):
            out["neck"] = neck
    return out


@lru_cache(maxsize=32)
def body_roles(rig: Rig) -> BodyRoles:
    """The limbs of ``rig`` (:func:`find_roles`); the first call for a rig logs
    :meth:`BodyRoles.warning` when a role is missing."""
    roles = find_roles(rig)
    if (line := roles.warning()) is not None:
        log.warning("%s", line)
    return roles
