"""Automatic humanoid name map: the five chains of a skeleton, found from its tree.

When no shipped name map fits a file that carries a skeleton (BVH), :func:`infer_map` finds the
chains every humanoid has (two legs, the spine, two arms, the neck and head) from the tree and its
rest pose, and places the rig's joints along them. The result is a **guess**: every choice comes
with its reason, the map is named ``auto``, and callers say so (``inspect`` prints it,
``inspect --write-map OUT.toml`` saves it for review and reuse with ``--map OUT.toml``).

Geometry is the rest pose (the hierarchy's OFFSETs summed from the root), in the file's unit.
With ``d(j)`` the path length from the root, ``reach(j)`` the longest path from ``j`` down to a
leaf and ``S = reach(root)`` the size of the skeleton:

1. **Coincident joints.** A joint less than ``ε = 0.005·S`` from its parent (a zero-length bone such
   as CMU's ``LHipJoint``) sits on the parent: it is looked through when counting branches.
2. **Branches.** At joint ``c``, a child branch ``k`` has length ``L_k = ‖X_k − X_c‖ + reach(k)``;
   it is significant when ``L_k ≥ 0.3·max_k L_k`` (fingers, twist bones, breasts and facial bones
   are not). A significant child within ``0.1·S`` of ``c`` that itself splits is expanded (a
   separate ``Pelvis`` bone between the hips and both thighs).
3. **Pelvis**: walking down from the root, the first joint with three or more significant
   branches. The spine is the branch with the most leaves (arms and head are beyond it); the legs
   are the two longest others (lengths within 25 %).
4. **Chest**: walking up the spine, the first joint with three or more significant branches; the
   arms are the two longest (within 25 %), the head branch the longest other.
5. **Up** ``û = (X_chest − X_pelvis)/‖·‖``; **forward** ``f̂`` = the mean of both feet's
   ankle → toe-tip directions with their ``û`` part removed; the actor's **left** is ``û × f̂``.
6. **Left and right** of each pair: name tokens first (:func:`wasou_ik.sides.name_side`: ``L``/``R``,
   ``Left``/``Right``, ``_l``/``_r``, ``.L``, ``l``/``r`` camel-case prefixes), else the side of ``û × f̂`` the chain starts on.

Joints along the chains (a chain's coincident joints count as one point, named by the first):

* **leg** (from the femur head ``pelvis``): the ankle is the first point after which the chain
  turns more than 50° away from straight down (the foot); the knee the point nearest half the
  path length femur head → ankle; the toe base the first point after the ankle, the toe end the
  last (with one point after the ankle, the toe base is placed at 2/3 of ankle → toe tip; a toe-end
  joint followed by its End Site ends the chain at the joint, as for the head top).
* **arm** (from the chest): shoulder ``s``, elbow ``e`` and wrist ``w`` minimise, with the path
  lengths clavicle ``L_c``, upper arm ``L_u``, forearm ``L_f`` and hand ``L_h``,

  .. math::

     \\ln^2\\frac{L_u}{1.2 L_f} + \\tfrac12 \\ln^2\\frac{L_c}{0.6 L_u} + \\tfrac14 \\ln^2\\frac{L_h}{0.7 L_f}

  (adult proportions: humerus ≈ 1.2 forearm, clavicle ≈ 0.6 humerus, hand ≈ 0.7 forearm). The
  clavicle joint is the joint before the shoulder.
* **spine**: hip = the pelvis joint, upper spine = the chest joint, lower and middle spine the
  first two joints between them (interpolated where the file has fewer).
* **head**: the head top is the highest joint (along ``û``) beyond the chest on the head branch;
  the neck the first point after the chest; the head the point nearest 45 % of the path
  neck → head top. When that top is less than 0.6 neck lengths above the head or more than 30°
  from straight up (median over frames: an eye bone, not the vertex), or nothing lies above the head, the head top is extrapolated to
  ``head + (head − neck)`` (CMU's proportions: neck → head 90 mm, head → top 92 mm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import RigMismatchError
from .name_map import NameMap
from .sides import name_side

#: The joints :func:`infer_map` places (the paper25 rig's).
PLACED = ("hip", "right_pelvis", "right_knee", "right_ankle", "right_toe_base", "right_toe_end",
          "left_pelvis", "left_knee", "left_ankle", "left_toe_base", "left_toe_end",
          "lower_spine", "middle_spine", "upper_spine",
          "right_clavicle", "right_shoulder", "right_elbow", "right_wrist",
          "left_clavicle", "left_shoulder", "left_elbow", "left_wrist", "neck", "head", "head_top")

_EPS, _SIGNIFICANT, _EXPAND = 0.005, 0.3, 0.1
_PAIR_RATIO = 0.75
_SHOULDER_BREADTH = 1.2
_FOOT_ANGLE_DEG = 50.0
_TOE_BASE_T = 2.0 / 3.0
_HEAD_T = 0.45
_HEAD_TOP_MIN = 0.6
_HEAD_TOP_TILT_DEG = 30.0



@dataclass(frozen=True)
class Skeleton:
    """A joint tree with its rest pose.

    Attributes
    ----------
    names:
        Joint names (BVH End Sites included as ``<Parent>_End``).
    parents:
        Parent index of each joint, ``-1`` for the root; a parent comes before its children.
    rest:
        ``(J, 3)`` rest-pose positions in the file's unit (OFFSETs summed from the root): bone
        lengths and branching come from it.
    poses:
        ``(K, J, 3)`` positions in some frames of the motion (same unit), for the directions (up,
        forward, the foot, left and right, shoulder breadth): a file's rest pose need not be a
        T-pose (iClone's OFFSETs point every bone along its own axis). ``None``: the rest pose.
    source:
        The file, for messages.
    end_site:
        True for BVH ``End Site`` tips (empty: none known). A chain that ends in a joint and then
        its End Site (``LeftToe_End`` → End Site, as Mixamo writes) is taken to end at the joint.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    rest: np.ndarray
    poses: np.ndarray | None = None
    source: str = ""
    end_site: tuple[bool, ...] = ()

    def is_end_site(self, j: int) -> bool:
        """True for a BVH ``End Site`` (a tip without channels), as far as the reader said."""
        return bool(self.end_site) and self.end_site[j]


@dataclass(frozen=True)
class InferredMap:
    """A guessed name map and the reason for each of its choices."""

    map: NameMap
    reasons: dict[str, str]  # rig joint or decision ("left_leg", "up", ...) -> why

    def describe(self) -> str:
        """One line per joint: ``joint = expression  (reason)``, then the decisions."""
        lines = [f"{j} = {_show(e)}  ({self.reasons.get(j, '')})" for j, e in self.map.joints.items()]
        lines += [f"{k}: {v}" for k, v in self.reasons.items() if k not in self.map.joints]
        return "\n".join(lines)


def _show(expr: object) -> str:
    return expr if isinstance(expr, str) else repr(expr)


class _Tree:
    """Children, path lengths and reaches of a :class:`Skeleton`."""

    def __init__(self, sk: Skeleton) -> None:
        self.sk = sk
        n = len(sk.names)
        self.kids: list[list[int]] = [[] for _ in range(n)]
        for j, p in enumerate(sk.parents):
            if p >= 0:
                if p >= j:
                    raise RigMismatchError(sk.source, "joints", "automatic mapping needs parents listed before children")
                self.kids[p].append(j)
        self.seg = np.array([np.linalg.norm(sk.rest[j] - sk.rest[p]) if p >= 0 else 0.0
                             for j, p in enumerate(sk.parents)])
        self.reach = np.zeros(n)
        self.leaves = np.zeros(n, dtype=int)
        for j in range(n - 1, -1, -1):
            if not self.kids[j]:
                self.leaves[j] = 1
            for k in self.kids[j]:
                self.reach[j] = max(self.reach[j], self.seg[k] + self.reach[k])
                self.leaves[j] += self.leaves[k]
        self.poses = sk.rest[None] if sk.poses is None or not len(sk.poses) else np.asarray(sk.poses, float)
        self.root = sk.parents.index(-1)
        self.size = float(self.reach[self.root]) or 1.0
        self.eps = _EPS * self.size

    def name(self, j: int) -> str:
        return self.sk.names[j]

    def dist(self, a: int, b: int) -> float:
        return float(np.linalg.norm(self.sk.rest[a] - self.sk.rest[b]))

    def effective_children(self, c: int) -> list[int]:
        """Children of ``c``, looking through children that coincide with it."""
        out = []
        for k in self.kids[c]:
            if self.dist(k, c) <= self.eps:
                out.extend(self.effective_children(k))
            else:
                out.append(k)
        return out

    def branch_length(self, c: int, k: int) -> float:
        return self.dist(k, c) + float(self.reach[k])

    def significant(self, c: int) -> list[int]:
        kids = self.effective_children(c)
        if not kids:
            return []
        lengths = [self.branch_length(c, k) for k in kids]
        top = max(lengths)
        return [k for k, L in zip(kids, lengths) if L >= _SIGNIFICANT * top and L > self.eps]

    def branches(self, c: int) -> list[int]:
        """Significant branches at ``c``; where ``c`` splits, a short joint that splits again is
        expanded (a separate ``Pelvis`` bone carrying both thighs)."""
        sig = self.significant(c)
        if len(sig) < 2:
            return sig
        out = []
        for k in sig:
            sub = self.significant(k)
            if self.dist(k, c) <= _EXPAND * self.size and len(sub) >= 2:
                out.extend(sub)
            else:
                out.append(k)
        return out

    def walk_to_split(self, start: int) -> tuple[int, list[int]]:
        """From ``start``, follow single significant children to the first joint with 3+ branches."""
        c = start
        while True:
            br = self.branches(c)
            if len(br) >= 3:
                return c, br
            if len(br) == 1:
                c = br[0]
                continue
            return c, br

    def chain(self, top: int, bottom: int) -> list[int]:
        """Joints from ``top`` (excluded) down to ``bottom`` (included)."""
        out = [bottom]
        while self.sk.parents[out[-1]] != top:
            p = self.sk.parents[out[-1]]
            if p < 0:
                raise ValueError("not a descendant")
            out.append(p)
        return out[::-1]

    def main_path(self, start: int) -> list[int]:
        """``start`` then, repeatedly, the child with the longest branch, down to a leaf."""
        out = [start]
        while self.kids[out[-1]]:
            c = out[-1]
            out.append(max(self.kids[c], key=lambda k: self.seg[k] + self.reach[k]))
        return out

    def groups(self, base: int, nodes: list[int]) -> list[tuple[list[int], float]]:
        """``base`` and ``nodes`` (a downward chain) as points: coincident joints merged, each
        with its path length from ``base``."""
        out: list[tuple[list[int], float]] = [([base], 0.0)]
        d = 0.0
        prev = base
        for j in nodes:
            step = self.dist(j, prev)
            if step <= self.eps:
                out[-1][0].append(j)
            else:
                d += step
                out.append(([j], d))
            prev = j
        return out


def _fail(sk: Skeleton, what: str) -> RigMismatchError:
    return RigMismatchError(sk.source, "joints", f"no shipped name map fits, and automatic mapping failed: {what}")


def _names(t: _Tree, nodes: list[int]) -> str:
    return ", ".join(t.name(k) for k in nodes)


def _side_votes(t: _Tree, nodes: list[int]) -> int:
    return sum(name_side(t.name(k)) for k in nodes)


def _assign_sides(t: _Tree, what: str, pair: tuple[int, int], chains: tuple[list[int], list[int]], centre: int,
                  left_axis: np.ndarray | None, reasons: dict[str, str]) -> tuple[int, int]:
    """``(left index, right index)`` into ``pair``; records the reason."""
    votes = [_side_votes(t, c) for c in chains]
    geo = None
    if left_axis is not None:  # (K, 3) per frame: which of the two lies further along the actor's left
        v = t.poses[:, pair[0]] - t.poses[:, pair[1]]
        lead = float(np.median(np.sum(v * left_axis, axis=1)))
        if abs(lead) > t.eps:
            geo = 0 if lead > 0 else 1
    if votes[0] * votes[1] < 0 or (votes[0] != votes[1] and 0 in votes):
        left = 0 if votes[0] > votes[1] else 1
        how = f"name tokens ({t.name(pair[left])} says left, {t.name(pair[1 - left])} says right)"
        if geo is not None and geo != left:
            how += "; the geometry says the opposite (mirrored?): names kept"
        elif geo is not None:
            how += "; geometry agrees"
    elif geo is not None:
        left = geo
        how = f"geometry: {t.name(pair[left])} lies on the actor's left (up × forward, toes point forward)"
    else:
        raise _fail(t.sk, f"cannot tell the left {what} from the right one ({_names(t, list(pair))}): "
                          "neither the names nor the geometry say")
    reasons[f"left_{what}"] = f"{t.name(pair[left])}: {how}"
    reasons[f"right_{what}"] = f"{t.name(pair[1 - left])}"
    return left, 1 - left


def _pick_pair(t: _Tree, c: int, branches: list[int], what: str, exclude: int | None = None) -> tuple[int, int]:
    rest = sorted((k for k in branches if k != exclude), key=lambda k: -t.branch_length(c, k))
    if len(rest) < 2:
        raise _fail(t.sk, f"found no two {what}s at {t.name(c)} (branches: {_names(t, branches)})")
    a, b = rest[0], rest[1]
    la, lb = t.branch_length(c, a), t.branch_length(c, b)
    if lb < _PAIR_RATIO * la:
        raise _fail(t.sk, f"the two longest branches at {t.name(c)} ({t.name(a)} {la:.3g}, {t.name(b)} {lb:.3g} "
                          f"file units) differ by more than 25 %: not a pair of {what}s")
    return a, b


def _angle_deg(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Angles between rows of ``v`` and ``w`` (``(K, 3)`` each), degrees."""
    c = np.sum(v * w, axis=-1) / np.maximum(np.linalg.norm(v, axis=-1) * np.linalg.norm(w, axis=-1), 1e-12)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def _ankle_index(t: _Tree, pts: list[tuple[list[int], float]], down: np.ndarray) -> int | None:
    """The first leg point (after the knee) where the chain turns > 50° from ``down`` (``(K, 3)``
    per frame), median over the frames."""
    for i in range(2, len(pts) - 1):
        v = t.poses[:, pts[i + 1][0][0]] - t.poses[:, pts[i][0][0]]
        if float(np.median(_angle_deg(v, down))) > _FOOT_ANGLE_DEG:
            return i
    return None


def _foot(t: _Tree, start: int, down: np.ndarray) -> tuple[int, int]:
    """``(ankle, toe tip)`` joints of the leg starting at ``start`` (the chain's end twice if no foot)."""
    path = t.main_path(start)
    pts = t.groups(start, path[1:])
    i = _ankle_index(t, pts, down)
    return (pts[i][0][0] if i is not None else path[-1]), path[-1]


def _leg(t: _Tree, start: int, down: np.ndarray, side: str, reasons: dict[str, str]) -> dict[str, object]:
    path = t.main_path(start)
    pts = t.groups(start, path[1:])
    ankle = _ankle_index(t, pts, down)
    if ankle is None:
        raise _fail(t.sk, f"the {side} leg ({_names(t, path)}) has no foot: it never turns more than "
                          f"{_FOOT_ANGLE_DEG:.0f}° from straight down after the knee")
    half = pts[ankle][1] / 2.0
    knee = min(range(1, ankle), key=lambda i: abs(pts[i][1] - half))
    name = lambda i: t.name(pts[i][0][0])  # noqa: E731
    out: dict[str, object] = {f"{side}_pelvis": name(0), f"{side}_knee": name(knee), f"{side}_ankle": name(ankle)}
    reasons[f"{side}_pelvis"] = f"first joint of the {side} leg chain (femur head)"
    reasons[f"{side}_knee"] = f"the leg's point nearest half of femur head → ankle ({pts[knee][1]:.3g} of {pts[ankle][1]:.3g})"
    reasons[f"{side}_ankle"] = f"after it the chain turns > {_FOOT_ANGLE_DEG:.0f}° from down (the foot)"
    if len(pts) - 1 - ankle >= 3 and t.sk.is_end_site(pts[-1][0][0]):
        pts = pts[:-1]  # toe base, toe end joint, its End Site: the toe end is the joint
    after = len(pts) - 1 - ankle
    out[f"{side}_toe_end"] = name(len(pts) - 1)
    reasons[f"{side}_toe_end"] = "the foot chain's tip"
    if after >= 2:
        out[f"{side}_toe_base"] = name(ankle + 1)
        reasons[f"{side}_toe_base"] = "the first joint after the ankle"
    else:
        out[f"{side}_toe_base"] = {"along": [name(ankle), name(len(pts) - 1)], "t": round(_TOE_BASE_T, 6)}
        reasons[f"{side}_toe_base"] = "GUESSED at 2/3 of ankle → toe tip: the foot has no toe joint"
    return out


def _arm_points(t: _Tree, chest: int, start: int) -> list[tuple[list[int], float]]:
    return t.groups(chest, t.chain(chest, start) + t.main_path(start)[1:])


def _shoulder_index(t: _Tree, own: list, other: list, hip_breadth: float) -> int | None:
    """First arm point whose distance to the other arm's point at the same place along the chain
    is at least 1.2 hip breadths (median over frames): the shoulders, not the clavicles' roots."""
    for i in range(1, min(len(own), len(other))):
        b = np.median(np.linalg.norm(t.poses[:, own[i][0][0]] - t.poses[:, other[i][0][0]], axis=1))
        if b >= _SHOULDER_BREADTH * hip_breadth:
            return i
    return None


def _arm(t: _Tree, pts: list[tuple[list[int], float]], s: int | None, side: str,
         reasons: dict[str, str]) -> dict[str, object]:
    n = len(pts)
    if n < 4:
        raise _fail(t.sk, f"the {side} arm ({', '.join(t.name(g[0]) for g, _ in pts)}) has fewer than a "
                          "shoulder, an elbow and a wrist")
    d = [p[1] for p in pts]
    end = d[-1]
    best, arg = np.inf, None
    for si in ([s] if s is not None and s < n - 2 else range(1, n - 2)):
        for e in range(si + 1, n - 1):
            for w in range(e + 1, n):
                lc, lu, lf, lh = d[si], d[e] - d[si], d[w] - d[e], end - d[w]
                cost = np.log(lu / (1.2 * lf)) ** 2 + 0.25 * (np.log(lh / (0.7 * lf)) ** 2 if lh > 0 else 4.0)
                if s is None:
                    cost += 0.5 * np.log(lc / (0.6 * lu)) ** 2
                if cost < best:
                    best, arg = cost, (si, e, w)
    shoulder_by_breadth = s is not None
    s, e, w = arg
    name = lambda i: t.name(pts[i][0][0])  # noqa: E731
    clav = pts[s - 1][0][-1]
    out: dict[str, object] = {f"{side}_clavicle": t.name(clav), f"{side}_shoulder": name(s),
                              f"{side}_elbow": name(e), f"{side}_wrist": name(w)}
    lens = f"clavicle {d[s]:.3g}, upper arm {d[e] - d[s]:.3g}, forearm {d[w] - d[e]:.3g}, hand {end - d[w]:.3g}"
    reasons[f"{side}_clavicle"] = "the joint before the shoulder"
    reasons[f"{side}_shoulder"] = (f"first arm point at least {_SHOULDER_BREADTH} hip breadths from the other arm"
                                   if shoulder_by_breadth else f"arm proportions ({lens} file units)")
    for j in ("elbow", "wrist"):
        reasons[f"{side}_{j}"] = f"arm proportions: upper arm ≈ 1.2 forearm, hand ≈ 0.7 forearm ({lens} file units; cost {best:.3f})"
    return out


def infer_map(skeleton: Skeleton, rig_name: str = "paper25") -> InferredMap:
    """A guessed paper25 name map for ``skeleton`` (see the module docstring).

    Raises :class:`RigMismatchError` naming the chain that could not be found.
    """
    t = _Tree(skeleton)
    sk = skeleton
    reasons: dict[str, str] = {}
    pelvis, br = t.walk_to_split(t.root)
    if len(br) < 3:
        raise _fail(sk, f"found no pelvis: walking down from {t.name(t.root)}, {t.name(pelvis)} splits into "
                        f"{len(br)} significant branch(es) ({_names(t, br)}), a pelvis splits into two legs and the spine")
    spine = max(br, key=lambda k: (t.leaves[k], t.branch_length(pelvis, k)))
    legs = _pick_pair(t, pelvis, br, "leg", exclude=spine)
    chest, cbr = t.walk_to_split(spine)
    if len(cbr) < 3:
        raise _fail(sk, f"found no chest: up the spine from {t.name(spine)}, {t.name(chest)} splits into "
                        f"{len(cbr)} significant branch(es) ({_names(t, cbr)}); a chest splits into two arms and the neck")
    arms = _pick_pair(t, chest, cbr, "arm")
    heads = [k for k in cbr if k not in arms]
    head_start = max(heads, key=lambda k: t.branch_length(chest, k))
    ups = t.poses[:, chest] - t.poses[:, pelvis]  # (K, 3) per frame
    norms = np.linalg.norm(ups, axis=1, keepdims=True)
    if not np.median(norms) > t.eps:
        raise _fail(sk, f"the chest {t.name(chest)} coincides with the pelvis {t.name(pelvis)}")
    ups = ups / np.maximum(norms, 1e-12)
    up = ups.mean(axis=0)
    up /= np.linalg.norm(up)
    reasons["pelvis"] = f"{t.name(pelvis)}: first joint splitting into legs ({_names(t, list(legs))}) and spine ({t.name(spine)})"
    reasons["chest"] = f"{t.name(chest)}: first joint up the spine splitting into arms ({_names(t, list(arms))}) and head ({t.name(head_start)})"

    # forward per frame from the feet: ankle -> toe tip with the up part removed; left = up x forward
    fwd = np.zeros_like(ups)
    for k in legs:
        ankle, tip = _foot(t, k, -ups)
        v = t.poses[:, tip] - t.poses[:, ankle]
        fwd += v - np.sum(v * ups, axis=1, keepdims=True) * ups
    fn = np.linalg.norm(fwd, axis=1, keepdims=True)
    left_axis = None
    if np.median(fn) > t.eps:
        left_axis = np.cross(ups, fwd / np.maximum(fn, 1e-12))
    leg_chains = tuple(t.main_path(k) for k in legs)
    arm_chains = tuple(t.chain(chest, k) + t.main_path(k)[1:] for k in arms)
    li, ri = _assign_sides(t, "leg", legs, leg_chains, pelvis, left_axis, reasons)
    ai, bi = _assign_sides(t, "arm", arms, arm_chains, chest, left_axis, reasons)

    joints: dict[str, object] = {"hip": t.name(pelvis)}
    reasons["hip"] = "the pelvis joint"
    joints.update(_leg(t, legs[ri], -ups, "right", reasons))
    joints.update(_leg(t, legs[li], -ups, "left", reasons))
    between = t.chain(pelvis, chest)[:-1]
    upper = t.name(chest)
    if len(between) >= 2:
        lower, middle = t.name(between[0]), t.name(between[1])
        joints.update(lower_spine=lower, middle_spine=middle)
        reasons["lower_spine"] = reasons["middle_spine"] = f"the first two spine joints between hip and chest ({_names(t, between)})"
    elif len(between) == 1:
        joints.update(lower_spine=t.name(between[0]), middle_spine={"along": [t.name(between[0]), upper], "t": 0.5})
        reasons["lower_spine"] = "the only spine joint between hip and chest"
        reasons["middle_spine"] = "GUESSED halfway lower spine → chest (no joint there)"
    else:
        joints.update(lower_spine={"along": [t.name(pelvis), upper], "t": round(1 / 3, 6)},
                      middle_spine={"along": [t.name(pelvis), upper], "t": round(2 / 3, 6)})
        reasons["lower_spine"] = reasons["middle_spine"] = "GUESSED at 1/3 and 2/3 of hip → chest (no spine joints)"
    joints["upper_spine"] = upper
    reasons["upper_spine"] = "the chest joint (where the arms branch)"
    hip_breadth = float(np.median(np.linalg.norm(t.poses[:, legs[0]] - t.poses[:, legs[1]], axis=1)))
    arm_pts = [_arm_points(t, chest, k) for k in arms]
    for i, side in ((bi, "right"), (ai, "left")):
        s = _shoulder_index(t, arm_pts[i], arm_pts[1 - i], hip_breadth) if hip_breadth > t.eps else None
        joints.update(_arm(t, arm_pts[i], s, side, reasons))

    # neck and head
    sub = [head_start]
    k = 0
    while k < len(sub):
        sub.extend(t.kids[sub[k]])
        k += 1
    height = lambda j: float(np.median(np.sum((t.poses[:, j] - t.poses[:, chest]) * ups, axis=1)))  # noqa: E731
    top = max(sub, key=height)
    pts = t.groups(chest, t.chain(chest, top))
    if len(pts) >= 5 and sk.is_end_site(pts[-1][0][0]):
        pts = pts[:-1]  # neck, head, a head-top joint and its End Site: the head top is the joint
    if len(pts) < 3:
        raise _fail(sk, f"the head branch ({_names(t, t.chain(chest, top))}) has fewer than a neck and a head")
    neck = pts[1]
    span = pts[-1][1] - neck[1]
    inner = list(range(2, len(pts) - 1))
    joints["neck"] = t.name(neck[0][0])
    reasons["neck"] = "the first joint of the head branch above the chest"
    if inner:
        h = min(inner, key=lambda i: abs(pts[i][1] - neck[1] - _HEAD_T * span))
        head, tip, nk = pts[h][0][0], pts[-1][0][0], neck[0][0]
        joints["head"] = t.name(head)
        reasons["head"] = f"nearest {_HEAD_T:.0%} of the path neck → head top"
        tilt = float(np.median(_angle_deg(t.poses[:, tip] - t.poses[:, head], ups)))
        if height(tip) - height(head) >= _HEAD_TOP_MIN * t.dist(head, nk) and tilt <= _HEAD_TOP_TILT_DEG:
            joints["head_top"] = t.name(tip)
            reasons["head_top"] = "the highest joint of the head branch"
        else:
            joints["head_top"] = {"along": [t.name(nk), t.name(head)], "t": 2.0}
            reasons["head_top"] = (f"GUESSED head + (head − neck): the highest joint of the head branch, {t.name(tip)}, "
                                   f"is not at least {_HEAD_TOP_MIN} neck lengths straight above the head ({tilt:.0f}° from up; "
                                   "an eye or a jaw, not the vertex)")
    else:
        joints["head"] = t.name(pts[-1][0][0])
        joints["head_top"] = {"along": [t.name(neck[0][0]), t.name(pts[-1][0][0])], "t": 2.0}
        reasons["head"] = "the highest joint of the head branch"
        reasons["head_top"] = "GUESSED head + (head − neck): nothing lies above the head"
    up_axis = None
    k = int(np.argmax(np.abs(up)))
    if abs(up[k]) > 0.9 and up[k] > 0:
        up_axis = "xyz"[k]
    reasons["up"] = f"pelvis → chest points along {'+' + up_axis if up_axis else np.round(up, 3).tolist()}"
    ordered = {j: joints[j] for j in PLACED}
    nmap = NameMap(name="auto", rig=rig_name, joints=ordered, up_axis=up_axis,
                   description="GUESSED from the skeleton's chains by wasou_ik.auto_map; review before reuse",
                   source=f"auto:{sk.source}")
    return InferredMap(nmap, reasons)
