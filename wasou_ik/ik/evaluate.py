"""Evaluation against a hidden ground truth: hide, match, reconstruct, compare.

``SECOND`` is a take with every joint. Every joint that a kimono hides (J ∖ J') is removed from
it; the result is the "kimono take". Then, as in production:

1. the actor is measured on the suit take and fitted to it (θ_M(n), issue 3);
2. the suit and kimono takes are matched on the visible joints (``matching.match``) at a common
   rate (the lower of the two, or ``match_fps``);
3. for every frame of SECOND (at its own rate) the suit pose at the matched fractional suit time,
   head-aligned (:mod:`.reference`), is the *copy* baseline; the IK's reference pose is that pose
   rotated about the head onto the kimono's visible joints (:mod:`.orientation`, ``align=True``);
4. IK (per frame or trajectory) moves the visible joints onto the kimono's within ``d``;
5. the reconstruction, the copy baseline and (``cobyla > 0``) the paper's COBYLA on a sample of
   frames are compared with the hidden truth (:mod:`.metrics`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from ..bones import bone_lengths
from ..errors import InputError, RigMismatchError
from ..rig import Rig
from ..take import Take
from .baselines import cobyla_frames, sample_indices
from .layout import q_layout
from .metrics import Figures, _clean, figures
from .orientation import align_to_visible
from .per_frame import FrameSolver, IpoptSettings, check_d, solve_frames
from .posture import PostureWeights
from .reference import ReferencePoses, reference_poses
from .result import INFEASIBLE, Reconstruction

log = logging.getLogger(__name__)

#: Bone-length tolerance between the suit's actor and the second take: max(abs, rel × length).
BONE_TOL_MM = 10.0
BONE_TOL_REL = 0.05

#: Highest rate the matching runs at by default (the paper matched at 59.94 fps; faster takes are
#: resampled for the matching only; IK and evaluation stay at the second take's own frames).
DEFAULT_MATCH_FPS = 60.0


def check_bones(actor_bones_mm: dict[str, float], take: Take, rig: Rig, tol_mm: float = BONE_TOL_MM,
                tol_rel: float = BONE_TOL_REL) -> None:
    """:class:`InputError` naming every bone whose length on ``take`` differs from the actor's.

    A bone differs when ``|ℓ_take − ℓ_actor| > max(tol_mm, tol_rel · ℓ_actor)``; only bones whose
    two ends are measured on ``take`` are compared (a kimono take measures none).
    """
    stats = bone_lengths(take, rig)
    bad = []
    for child, st in stats.items():
        if st.valid_frames == 0 or child not in actor_bones_mm:
            continue
        ref = actor_bones_mm[child]
        if abs(st.median_mm - ref) > max(tol_mm, tol_rel * ref):
            bad.append(f"{st.parent}->{child} {st.median_mm:.1f} mm vs {ref:.1f} mm")
    if bad:
        raise InputError(take.source or "take", "bones",
                         "bone lengths differ from the suit actor's by more than "
                         f"max({tol_mm:g} mm, {tol_rel:.0%}): " + "; ".join(bad)
                         + " (different rigs or actors?)")


@dataclass
class PairContext:
    """Everything computed before the IK (kept so that benchmarks can rerun the IK alone)."""

    rig: Rig
    actor: object
    fk: object
    layout: object
    suit: Take
    second: Take
    q_suit: np.ndarray
    correspondence: object
    reference: ReferencePoses
    targets_mm: np.ndarray
    truth_mm: np.ndarray
    seconds: dict[str, float] = field(default_factory=dict)
    copy: ReferencePoses | None = None  # head-aligned only (§7.1); ``reference`` may be re-oriented

    @property
    def copy_poses(self) -> ReferencePoses:
        """The copy baseline's poses (the head-aligned suit poses, before any re-orientation)."""
        return self.reference if self.copy is None else self.copy


def _suit_times(corr, second: Take, suit: Take, match_fps: float) -> np.ndarray:
    """Fractional suit frame (suit's own rate) for every SECOND frame (its own rate)."""
    k_match = second.frames * (match_fps / second.fps)
    s_match = corr.suit_time(k_match)
    return s_match * (suit.fps / match_fps)


def prepare_pair(suit: Take, second: Take, rig: Rig, *, match_fps: float | None = None, solver: str = "trws",
                 match_params=None, align: bool = True) -> PairContext:
    """Steps 1-3 of the module docstring (``align=False``: the IK starts from the copy pose).

    A rig without its IK tables gets one warning line naming the joints and the defaults used."""
    from matching import MatchingInputError, match

    from ..actor import generate_urdf_for_take, load_actor
    from ..actor.casadi_fk import casadi_fk
    from ..actor.suit_fit import fit_suit

    warning = rig.ik_defaults_warning()
    if warning:
        log.warning("%s", warning)
    for take, name in ((suit, "SUIT"), (second, "SECOND")):
        missing = [j for j in rig.joints if j not in take.joints]
        if missing:
            raise RigMismatchError(take.source or name, "joints", f"lacks rig joints {missing}")
    suit = suit.select(list(rig.joints)).with_up_axis("z")
    second = second.select(list(rig.joints)).with_up_axis("z")
    secs: dict[str, float] = {}
    t0 = time.perf_counter()
    actor = load_actor(rig=rig, text=generate_urdf_for_take(suit, rig))
    check_bones(actor.bone_lengths_mm(), second, rig)
    fk = casadi_fk(actor)
    layout = q_layout(actor.model)
    fit = fit_suit(actor, suit)
    secs["actor_fit"] = time.perf_counter() - t0
    kimono = second.masked(list(rig.hidden))
    rate = float(match_fps) if match_fps else min(suit.fps, second.fps, DEFAULT_MATCH_FPS)
    vis = list(rig.visible)
    t0 = time.perf_counter()
    s_m = suit.select(vis) if abs(suit.fps - rate) < 1e-9 else suit.select(vis).resample(rate)
    k_m = kimono.select(vis) if abs(kimono.fps - rate) < 1e-9 else kimono.select(vis).resample(rate)
    try:
        corr = match(s_m.positions, k_m.positions, joints=tuple(vis), fps=rate, suit_first_frame=s_m.first_frame,
                     kimono_first_frame=k_m.first_frame, params=match_params, solver=solver)
    except MatchingInputError as exc:
        raise InputError(getattr(exc, "source", "match"), getattr(exc, "field", "match"),
                         getattr(exc, "problem", str(exc))) from None
    secs["match"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    s_time = _suit_times(corr, second, suit, rate)
    ref_i = rig.joints.index(rig.reference)
    ref = reference_poses(fk, layout, fit.q, suit.first_frame, s_time, kimono.positions[:, ref_i], ref_i,
                          offset_mm=corr.offset_mm)
    targets = kimono.positions[:, [rig.joints.index(j) for j in rig.visible]]
    copy = ref
    if align:
        ref = align_to_visible(copy, targets, tuple(rig.joints), tuple(rig.visible), second.fps,
                               reference_joint=rig.reference, feet=rig.feet)
    secs["reference"] = time.perf_counter() - t0
    return PairContext(rig=rig, actor=actor, fk=fk, layout=layout, suit=suit, second=second, q_suit=fit.q,
                       correspondence=corr, reference=ref, targets_mm=targets, truth_mm=np.array(second.positions),
                       seconds=secs, copy=copy)


@dataclass(frozen=True)
class Evaluation:
    """Figures of one evaluation run (see :meth:`to_dict` for the JSON shape)."""

    ik: Figures
    baselines: dict[str, Figures]
    seconds: dict[str, float]
    mode: str
    d_mm: float
    ratio_to_copy: float
    ik_ms_per_frame_median: float
    status_counts: dict[str, int]
    cobyla: dict = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        """One JSON object: the IK figures at top level, plus ``baselines``, ``seconds`` etc."""
        d = self.ik.to_dict()
        d.update({
            "baselines": {k: v.to_dict() for k, v in self.baselines.items()},
            "seconds": dict(self.seconds), "mode": self.mode, "d_mm": self.d_mm,
            "ratio_to_copy": self.ratio_to_copy, "ik_ms_per_frame_median": self.ik_ms_per_frame_median,
            "status_counts": dict(self.status_counts), "cobyla_vs_ipopt": dict(self.cobyla),
            "warnings": list(self.warnings),
        })
        return _clean(d)


def run_ik(ctx: PairContext, *, d_mm: float = 5.0, mode: str = "frame", weights: PostureWeights | None = None,
           settings: IpoptSettings | None = None, window: int = 20, overlap: int = 6,
           smooth: float | None = None) -> Reconstruction:
    """Step 4 on a prepared pair."""
    rig = ctx.rig
    if weights is None:
        weights = PostureWeights.for_rig(rig)
    solver = FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, weights, settings)
    ref = ctx.reference
    if mode == "frame":
        return solve_frames(solver, ref.q, ref.positions_mm, ctx.targets_mm, ctx.second.frames, ctx.second.fps, d_mm)
    if mode == "trajectory":
        from .trajectory import TrajectorySolver, solve_trajectory

        kw = {} if smooth is None else {"smooth": smooth}
        ts = TrajectorySolver(solver, window=window, **kw)
        return solve_trajectory(ts, ref.q, ref.positions_mm, ctx.targets_mm, ctx.second.frames, ctx.second.fps,
                                d_mm, overlap=overlap)
    raise InputError("--mode", "mode", f"must be 'frame' or 'trajectory', got {mode!r}")


def evaluate_pair(suit: Take, second: Take, rig: Rig, *, d_mm: float = 5.0, mode: str = "frame", cobyla: int = 0,
                  weights: PostureWeights | None = None, settings: IpoptSettings | None = None,
                  match_fps: float | None = None, solver: str = "trws", window: int = 20, overlap: int = 6,
                  ctx: PairContext | None = None) -> tuple[Evaluation, Reconstruction, PairContext]:
    """The whole evaluation (see the module docstring)."""
    d = check_d(d_mm)
    if cobyla < 0:
        raise InputError("--cobyla", "cobyla", f"number of frames must be >= 0, got {cobyla}")
    if ctx is None:
        ctx = prepare_pair(suit, second, rig, match_fps=match_fps, solver=solver)
    if weights is None:
        weights = PostureWeights.for_rig(ctx.rig)
    secs = dict(ctx.seconds)
    t0 = time.perf_counter()
    rec = run_ik(ctx, d_mm=d, mode=mode, weights=weights, settings=settings, window=window, overlap=overlap)
    secs["ik"] = time.perf_counter() - t0
    joints = rig.joints
    ik_fig = figures(rec.positions, ctx.truth_mm, joints, rig.hidden, rig.visible, d, rec.visible_error_mm,
                     infeasible_frames=rec.count(INFEASIBLE), flagged_frames=int(rec.flagged.sum()),
                     seconds_per_frame_median=float(np.median(rec.seconds)) if rec.n_frames else float("nan"))
    ref = ctx.copy_poses
    copy_err = np.linalg.norm(ref.positions_mm[:, [joints.index(j) for j in rig.visible]] - ctx.targets_mm, axis=2)
    copy_fig = figures(ref.positions_mm, ctx.truth_mm, joints, rig.hidden, rig.visible, d, copy_err)
    baselines = {"copy": copy_fig}
    cob = {}
    if cobyla > 0:
        idx = sample_indices(rec.n_frames, cobyla)
        fs = FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, weights, settings)
        t0 = time.perf_counter()
        # the paper's solver from the paper's start: the head-aligned suit pose (§7.1)
        cr = cobyla_frames(fs.model, ctx.fk, ref.q, ref.positions_mm, ctx.targets_mm, idx, d)
        secs["cobyla"] = time.perf_counter() - t0
        fig = figures(cr.positions_mm, ctx.truth_mm[idx], joints, rig.hidden, rig.visible, d, cr.visible_error_mm,
                      flagged_frames=int((~cr.success).sum()),
                      seconds_per_frame_median=float(np.median(cr.seconds)) if len(idx) else float("nan"))
        baselines["cobyla"] = fig
        ipopt_same = figures(rec.positions[idx], ctx.truth_mm[idx], joints, rig.hidden, rig.visible, d,
                             rec.visible_error_mm[idx],
                             seconds_per_frame_median=float(np.median(rec.seconds[idx])))
        cob = {"frames": [int(f) for f in rec.frames[idx]],
               "cobyla_s_per_frame_median": fig.seconds_per_frame_median,
               "ipopt_s_per_frame_median": ipopt_same.seconds_per_frame_median,
               "cobyla_within_d_fraction": fig.within_d_fraction, "ipopt_within_d_fraction": ipopt_same.within_d_fraction,
               "cobyla_occluded_mpjpe_mm": fig.occluded_mpjpe_mm, "ipopt_occluded_mpjpe_mm": ipopt_same.occluded_mpjpe_mm,
               "cobyla_visible_max_mm": fig.visible_max_mm, "ipopt_visible_max_mm": ipopt_same.visible_max_mm}
    ratio = ik_fig.occluded_mpjpe_mm / copy_fig.occluded_mpjpe_mm if copy_fig.occluded_mpjpe_mm else float("nan")
    names = rec.status_names()
    counts = {s: names.count(s) for s in sorted(set(names))}
    ev = Evaluation(ik=ik_fig, baselines=baselines, seconds=secs, mode=mode, d_mm=d, ratio_to_copy=float(ratio),
                    ik_ms_per_frame_median=1000.0 * ik_fig.seconds_per_frame_median, status_counts=counts, cobyla=cob,
                    warnings=tuple(w for w in (rig.ik_defaults_warning(), suit.map_warning(), second.map_warning()) if w))
    return ev, rec, ctx
