"""The actor's rest bone offsets measured on a suit take.

Lengths. For a bone ``p -> c`` the per-frame length ``ℓ(n) = ‖X_c(n) − X_p(n)‖`` is summarised by
:func:`wasou_ik.bones.bone_lengths`: the median is the model's bone length, the interquartile spread
``Q3 − Q1`` says whether the take is one rigid skeleton. A bone is rejected (InputError naming it)
when fewer than ``min_frames`` frames see both ends, or when its spread exceeds
``max(abs_spread_mm, rel_spread · median)``. A zero median (CMU collars sit on the spine) gives a
zero offset; nothing is divided by it.

Directions. Bones hanging from the same joint ``j`` turn together (one rotation ``R_j``), so their
relative geometry — the *group* ``{X_c − X_j : c child of j}`` — must be measured, not assumed.
For a joint with at least two non-collinear non-zero bones the group of each frame ``V(n)``
(k×3) is rotated onto a reference frame's group by Kabsch's method (``R(n) = argmin_R Σ_c
‖R v_c(n) − v_c(ref)‖²``), the element-wise median over frames is the measured shape ``S``, and ``S``
is finally rotated by Kabsch onto the template ``T = {ℓ_c u_c}`` so that the rest pose stays a
T-pose. A joint with a single non-zero bone gets ``o_c = ℓ_c u_c`` directly (its orientation is free).
The group residual (median over frames of the RMS distance between ``R(n) V(n)`` and ``S``) is
reported: it is ~0 for a skeleton-driven take.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bones import BoneStats, bone_lengths
from ..errors import InputError, RigMismatchError
from ..rig import Rig
from ..take import Take
from .rotation_fit import kabsch

#: Below this median length (mm) a bone is treated as zero-length.
ZERO_LENGTH_MM = 1e-6


@dataclass(frozen=True)
class Measurement:
    """Rest offsets of an actor measured on a take.

    Attributes
    ----------
    source:
        The take's source.
    offsets_mm:
        Rest offset ``o_c`` (mm, parent frame of the rest pose) of each bone, keyed by child joint.
    bones:
        :class:`~wasou_ik.bones.BoneStats` of each bone (median, spread, ...), keyed by child joint.
    group_residual_mm:
        For each joint with ≥ 2 non-collinear bones: median RMS (mm) of the group's deviation from
        its measured rigid shape.
    """

    source: str
    offsets_mm: dict[str, np.ndarray]
    bones: dict[str, BoneStats]
    group_residual_mm: dict[str, float]

    def table(self) -> list[str]:
        """One line per bone: ``parent -> child  median  spread  frames``."""
        rows = [f"{'bone':<32} {'median mm':>10} {'spread mm':>10} {'frames':>7}"]
        for child, st in self.bones.items():
            rows.append(f"{st.parent + ' -> ' + child:<32} {st.median_mm:10.3f} {st.spread_mm:10.4f} {st.valid_frames:7d}")
        for joint, r in self.group_residual_mm.items():
            rows.append(f"group at {joint:<23} residual {r:.4f} mm")
        return rows

    def summary_comment(self) -> str:
        """A one-paragraph provenance comment for the URDF."""
        worst = max(self.bones.values(), key=lambda s: s.spread_mm, default=None)
        w = f"; largest spread {worst.spread_mm:.3f} mm ({worst.parent} -> {worst.child})" if worst else ""
        return f"measured on {self.source}: median bone lengths over valid frames{w}"


def _template_dirs(take: Take, rig: Rig) -> dict[str, np.ndarray]:
    """Rest direction per bone (the rig's ``[rest]``); for bones without one, the median measured direction."""
    out = {}
    for parent, child in rig.bones:
        d = rig.rest_direction(child)
        if d is not None:
            out[child] = np.array(d)
            continue
        seg = take.joint(child) - take.joint(parent)
        n = np.linalg.norm(seg, axis=1)
        ok = np.isfinite(n) & (n > ZERO_LENGTH_MM)
        d = np.median(seg[ok] / n[ok, None], axis=0) if ok.any() else np.array([0.0, 0.0, 1.0])
        nd = np.linalg.norm(d)
        out[child] = d / nd if nd > 0 else np.array([0.0, 0.0, 1.0])
    return out


def measure_offsets(take: Take, rig: Rig, min_frames: int = 10, abs_spread_mm: float = 20.0,
                    rel_spread: float = 0.10) -> Measurement:
    """Measure the rest offsets of every bone of ``rig`` on ``take`` (see the module docstring)."""
    src = take.source or "take"
    missing = [j for j in rig.joints if j not in take.joints]
    if missing:
        raise RigMismatchError(src, "joints", f"the take lacks rig joints {missing}")
    if take.up_axis != "z":
        take = take.with_up_axis("z")
    stats = bone_lengths(take, rig)
    for parent, child in rig.bones:
        st = stats[child]
        if st.valid_frames < min_frames:
            raise InputError(src, f"bone {parent} -> {child}",
                             f"only {st.valid_frames} frames see both ends; at least {min_frames} are needed to measure it")
        limit = max(abs_spread_mm, rel_spread * st.median_mm)
        if st.spread_mm > limit:
            raise InputError(src, f"bone {parent} -> {child}",
                             f"length spread (IQR) {st.spread_mm:.1f} mm around a median of {st.median_mm:.1f} mm "
                             f"exceeds {limit:.1f} mm: the take is not one rigid skeleton")
    dirs = _template_dirs(take, rig)
    offsets: dict[str, np.ndarray] = {}
    residual: dict[str, float] = {}
    for joint in rig.joints:
        kids = [c for c in rig.children(joint) if stats[c].median_mm > ZERO_LENGTH_MM]
        for c in rig.children(joint):
            offsets[c] = dirs[c] * stats[c].median_mm if c in kids else np.zeros(3)
        if len(kids) < 2:
            continue
        vec = np.stack([take.joint(c) - take.joint(joint) for c in kids], axis=1)  # (F, k, 3)
        ok = np.isfinite(vec).all(axis=(1, 2))
        if ok.sum() < min_frames:
            continue
        v = vec[ok]
        ref = v[0]
        rot = kabsch(v, np.broadcast_to(ref, v.shape))
        aligned = v @ np.swapaxes(rot, -1, -2)
        shape = np.median(aligned, axis=0)
        # collinear bones (e.g. a spine continuing a straight chain) leave the group's twist free
        norms = np.linalg.norm(shape, axis=1)
        cross = max(np.linalg.norm(np.cross(shape[a], shape[b])) / (norms[a] * norms[b])
                    for a in range(len(kids)) for b in range(a + 1, len(kids)))
        if cross < 0.05:
            continue
        rot_s = kabsch(aligned, np.broadcast_to(shape, aligned.shape))
        resid = np.sqrt(np.mean(np.sum((aligned @ np.swapaxes(rot_s, -1, -2) - shape) ** 2, axis=-1), axis=-1))
        residual[joint] = float(np.median(resid))
        templ = np.stack([dirs[c] * stats[c].median_mm for c in kids])
        r = kabsch(shape, templ)
        for c, o in zip(kids, shape @ r.T):
            offsets[c] = o
    return Measurement(source=src, offsets_mm=offsets, bones={c: stats[c] for _p, c in rig.bones},
                       group_residual_mm=residual)
