"""Left, right and mirror partners of joints, told from their names: the one home of the rule.

A name is split into tokens: at ``_ . - | space``, then at case changes and digits
(``J_Bip_L_Hand`` → ``J Bip L Hand``, ``LeftUpLeg`` → ``Left Up Leg``, ``lShldr`` → ``l Shldr``,
``LHipJoint`` → ``L Hip Joint``, ``ThighL`` → ``Thigh L``), after a ``namespace:`` prefix is dropped.
A token ``l``/``left``/``lft`` says left and ``r``/``right``/``rgt``/``rt`` says right (any case); a
name saying both or neither is on no side (``lowerback``, ``lhand``: one token, so no side).

The name's **stem** is its other tokens, lower-cased and joined by ``_`` (``ThighL``, ``L_Thigh``,
``thigh.l``, ``lThigh`` and ``left_thigh`` all have stem ``thigh``). Two joints are mirror partners
when one says left, the other right, and their stems are equal; a left joint with more than one
such right joint has no partner (ambiguous, never guessed).

**Explicit pairs come first.** A rig TOML may state its mirror pairs in a ``[sides]`` table
(``left joint = "its right partner"``, :class:`wasou_ik.rig.Rig.sides`); those pairs are taken as
written, whatever the names say, and their joints are left out of the name rule, which pairs the
other joints. Code holding a rig asks :meth:`wasou_ik.rig.Rig.lateral_pairs` /
:meth:`wasou_ik.rig.Rig.side`, which pass the table as ``explicit`` to the functions below.

Used by the automatic name map (:mod:`wasou_ik.auto_map`), the IK's body frame and heading pair
(:mod:`matching.body_frame`), the camera joint sets' flip pairs, the bone plausibility check and
the drawings' side colours.
"""

from __future__ import annotations

import re
from typing import Iterable, Sequence

LEFT, RIGHT, MIDLINE = 1, -1, 0

_TOKEN = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")
_LEFT, _RIGHT = frozenset({"l", "left", "lft"}), frozenset({"r", "right", "rgt", "rt"})


def _tokens(name: str) -> list[str]:
    base = name.split(":")[-1]
    return [t.lower() for part in re.split(r"[_.\-\s|]+", base) for t in _TOKEN.findall(part)]


def name_side(name: str, explicit: Sequence[tuple[str, str]] = ()) -> int:
    """``+1`` (:data:`LEFT`) when a name says left (``LeftArm``, ``J_Bip_L_Hand``, ``thigh_l``,
    ``Hand.L``, ``lShldr``, ``ThighL``), ``-1`` (:data:`RIGHT`) when it says right, ``0`` when it
    says neither or both. A joint in an ``explicit`` ``(left, right)`` pair takes its side from the pair."""
    for left, right in explicit:
        if name == left:
            return LEFT
        if name == right:
            return RIGHT
    tokens = _tokens(name)
    return int(any(t in _LEFT for t in tokens)) - int(any(t in _RIGHT for t in tokens))


def side_stem(name: str) -> str:
    """The name without its side token, lower-cased, tokens joined by ``_`` (``left_toe_base`` →
    ``toe_base``, ``ForeArmR`` → ``fore_arm``); a midline name's tokens alone (``Spine1`` → ``spine_1``)."""
    return "_".join(t for t in _tokens(name) if t not in _LEFT and t not in _RIGHT)


def lateral_pairs(joints: Sequence[str], among: Iterable[str] | None = None,
                  explicit: Sequence[tuple[str, str]] = ()) -> tuple[tuple[str, str], ...]:
    """``(left, right)`` mirror partners (module docstring) with both members in ``among`` (default:
    ``joints``), in the order of the left members in ``joints``.

    ``explicit`` pairs (a rig's ``[sides]`` table) are used as given when both members are in
    ``among``; every joint named in ``explicit`` is left out of the name rule.
    """
    pool = list(dict.fromkeys(joints if among is None else among))
    inside = set(pool)
    stated = {a: b for a, b in explicit}
    named = {j for pair in explicit for j in pair}
    right: dict[str, list[str]] = {}
    for n in pool:
        if n not in named and name_side(n) == RIGHT:
            right.setdefault(side_stem(n), []).append(n)
    out = []
    for n in joints:
        if n not in inside:
            continue
        if n in stated:
            if stated[n] in inside:
                out.append((n, stated[n]))
        elif n not in named and name_side(n) == LEFT and len(m := right.get(side_stem(n), [])) == 1:
            out.append((n, m[0]))
    return tuple(out)

