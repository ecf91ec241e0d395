"""Evaluation against a hidden ground truth: hide, match, reconstruct, compare.

``SECOND`` is a take with every joint. Every joint that a kimono hides (J ∖ J') is removed from
it; the result is the "kimono take". Then, through the same steps as production
(:mod:`wasou_ik.steps`):

1. the actor is measured on the suit take and fitted to it (θ_M(n));
2. the suit and kimono takes are matched on the visible joints (:func:`wasou_ik.steps.match_takes`)
   at the matcher's one rate (:attr:`matching.MatchParams.rate`, 59.94 fps, or ``match_fps``);
3. for every frame of SECOND (at its own rate) the suit pose at the matched fractional suit time,
   head-aligned, is the *copy* baseline; the IK's reference pose is that pose rotated about the
   head onto the kimono's visible joints (:func:`wasou_ik.steps.prepare_ik`);
4. IK (a solver of :mod:`wasou_ik.ik.solver` chosen by name) moves the visible joints onto the
   kimono's within ``d``;
5. the reconstruction, the copy baseline and (``cobyla > 0``) the paper's COBYLA on a sample of
   frames are compared with the hidden truth (:mod:`.metrics`, :mod:`.baselines`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from typing import TYPE_CHECKING

from .. import steps
from ..bones import bone_lengths
from ..errors import InputError
from ..ik.result import INFEASIBLE, Reconstruction
from ..jsonable import jsonable
from ..rig import Rig
from ..take import Take

if TYPE_CHECKING:
    from ..actor.model import ActorModel
    from ..gap_filling import GapFill, GapLimits
    from ..ik.reference import ReferencePoses
    from ..ik.per_frame import IpoptSettings
    from ..ik.posture import PostureWeights
    from matching.correspondence import Correspondence, FlagSummary
from .baselines import CobylaComparison, cobyla_comparison, copy_figures, pose_model_figures
from .match_oracle import OracleAgreement, correspondence_agreement
from .metrics import Figures, figures

#: Bone-length tolerance between the suit's actor and the second take: max(abs, rel × length).
BONE_TOL_MM = 10.0
BONE_TOL_REL = 0.05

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


@dataclass(frozen=True)
class PairContext:
    """Everything computed before the IK (kept so that benchmarks can rerun the IK alone).

    ``ik`` is the production IK input (:class:`wasou_ik.steps.IKInput`); ``truth_mm`` the
    second take's every joint, the hidden ground truth; ``gaps`` what gap filling did (``None``:
    not run). ``suit`` and ``q_suit`` are the suit take as the correspondence matched it and its
    fit: its mirror image when the second take mirrors it (:func:`wasou_ik.steps.suit_as_matched`).
    """

    rig: Rig
    suit: Take
    second: Take
    q_suit: np.ndarray
    correspondence: Correspondence
    ik: steps.IKInput
    truth_mm: np.ndarray
    seconds: dict[str, float] = field(default_factory=dict)
    gaps: GapFill | None = None

    @property
    def actor(self) -> ActorModel:
        """The actor measured on the suit take."""
        return self.ik.actor

    @property
    def fk(self) -> object:
        """The actor's CasADi forward kinematics."""
        return self.ik.fk

    @property
    def layout(self) -> object:
        """The actor's configuration layout."""
        return self.ik.layout

    @property
    def reference(self) -> ReferencePoses:
        """The IK's reference poses (re-oriented copy poses)."""
        return self.ik.reference

    @property
    def copy_poses(self) -> ReferencePoses:
        """The copy baseline's poses (the head-aligned suit poses, before any re-orientation)."""
        return self.ik.copy

    @property
    def targets_mm(self) -> np.ndarray:
        """The kimono's visible joints."""
        return self.ik.targets_mm


def require_truth(second: Take, rig: Rig) -> None:
    """Refuse a second take whose hidden joints have no sample: every figure would be NaN.

    Only the figures need the truth; :func:`prepare_pair` itself never reads it (a test runs it on
    the blind take and gets the identical reconstruction)."""
    empty = [j for j in rig.hidden if j in second.joints and not np.isfinite(second.joint(j)).any()]
    if empty:
        raise InputError(second.source or "SECOND", "joints",
                         f"the hidden joints {', '.join(empty)} have no sample: the second take must carry "
                         f"every rig joint (the hidden truth the evaluation compares with)")


def prepare_pair(suit: Take, second: Take, rig: Rig, *, match_fps: float | None = None, solver: str = "trws",
                 match_params=None, align: bool = True, gaps: GapLimits | None = None) -> PairContext:
    """Steps 1-3 of the module docstring (``align=False``: the IK starts from the copy pose).

    A rig without its IK tables gets one warning line naming the joints and the defaults used."""
    suit = steps.require_joints(suit, rig.joints, "SUIT")
    second = steps.require_joints(second, rig.joints, "SECOND")
    secs: dict[str, float] = {}
    t0 = time.perf_counter()
    actor = steps.measure_actor(suit, rig)
    check_bones(actor.bone_lengths_mm(), second, rig)
    fit = steps.fit_suit(actor, suit)
    secs["actor_fit"] = time.perf_counter() - t0
    kimono, _truth = steps.hide_occluded(second, rig)
    filled = None
    if gaps is not None:  # short gaps before the matching, longer ones from the matched suit motion
        t0 = time.perf_counter()
        filled = steps.fill_gaps(kimono, rig, gaps, suit)
        kimono = filled.take
        secs["gaps"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    corr = steps.match_takes(suit, kimono, rig, params=match_params, solver=solver, fps=match_fps)
    secs["match"] = time.perf_counter() - t0
    if gaps is not None and filled is not None:
        t0 = time.perf_counter()
        filled = filled.then(steps.fill_gaps(kimono, rig, gaps, suit, corr))
        kimono = filled.take
        secs["gaps"] += time.perf_counter() - t0
    t0 = time.perf_counter()
    ik = steps.prepare_ik(actor, suit, fit, kimono, corr, rig, align=align, gaps=filled)
    secs["reference"] = time.perf_counter() - t0
    # the suit take as matched (its mirror image, if so) and its fit, for the oracle and the diagnostics
    return PairContext(rig=rig, suit=ik.suit, second=second, q_suit=ik.suit_fit.q, correspondence=corr, ik=ik,
                       truth_mm=np.array(second.positions), seconds=secs, gaps=filled)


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
    cobyla: CobylaComparison | None = None
    warnings: tuple[str, ...] = ()
    gaps: dict[str, int] = field(default_factory=dict)
    match_flags: FlagSummary | None = None
    match_oracle: OracleAgreement | None = None
    prior: Figures | None = None

    @property
    def prior_ratio(self) -> float:
        """The pose model alone's occluded MPJPE over the copy baseline's (NaN without it)."""
        c = self.baselines["copy"].occluded_mpjpe_mm
        return float(self.prior.occluded_mpjpe_mm / c) if self.prior is not None and c else float("nan")

    def to_dict(self) -> dict:
        """One JSON object: the IK figures at top level, plus ``baselines``, ``seconds``, ``prior``
        (the pose model alone, with its ``ratio_to_copy``; ``null`` without it) etc."""
        d = self.ik.to_dict()
        d.update({
            "baselines": {k: v.to_dict() for k, v in self.baselines.items()},
            "seconds": dict(self.seconds), "mode": self.mode, "d_mm": self.d_mm,
            "ratio_to_copy": self.ratio_to_copy, "ik_ms_per_frame_median": self.ik_ms_per_frame_median,
            "status_counts": dict(self.status_counts), "cobyla_vs_ipopt": self.cobyla.as_dict() if self.cobyla is not None else {},
            "warnings": list(self.warnings), "gaps": dict(self.gaps), "match_flags": self.match_flags.as_dict() if self.match_flags is not None else {},
            "match_oracle": self.match_oracle.as_dict() if self.match_oracle is not None else {},
            "prior": None if self.prior is None else {**self.prior.to_dict(), "ratio_to_copy": self.prior_ratio},
        })
        return jsonable(d)


def evaluate_pair(suit: Take, second: Take, rig: Rig, *, d_mm: float = 5.0, mode: str = "frame", cobyla: int = 0,
                  weights: PostureWeights | None = None, settings: IpoptSettings | None = None,
                  match_fps: float | None = None, solver: str = "trws", window: int = 20, overlap: int = 6,
                  ctx: PairContext | None = None,
                  gaps: GapLimits | None = None) -> tuple[Evaluation, Reconstruction, PairContext]:
    """The whole evaluation (see the module docstring); ``gaps`` fills the kimono take's visible
    gaps (:func:`wasou_ik.steps.fill_gaps`; soft targets with their σ in the IK)."""
    if cobyla < 0:
        raise InputError("evaluation", "cobyla", f"number of frames must be >= 0, got {cobyla}")
    require_truth(second if ctx is None else ctx.second, rig)
    if ctx is None:
        ctx = prepare_pair(suit, second, rig, match_fps=match_fps, solver=solver, gaps=gaps)
    secs = dict(ctx.seconds)
    t0 = time.perf_counter()
    rec = steps.solve_ik(ctx.ik, d_mm=d_mm, mode=mode, weights=weights, settings=settings, window=window,
                         overlap=overlap)
    secs["ik"] = time.perf_counter() - t0
    d = rec.d_mm
    joints = rig.joints
    ik_fig = figures(rec.positions, ctx.truth_mm, joints, rig.hidden, rig.visible, d, rec.visible_error_mm,
                     infeasible_frames=rec.count(INFEASIBLE), ik_flagged_frames=int(rec.ik_flagged.sum()),
                     match_doubtful_frames=int(rec.match_doubtful.sum()),
                     seconds_per_frame_median=float(np.median(rec.seconds)) if rec.n_frames else float("nan"))
    copy_fig = copy_figures(ctx.ik, ctx.truth_mm, d)
    baselines = {"copy": copy_fig}
    cob = None
    if cobyla > 0:
        t0 = time.perf_counter()
        baselines["cobyla"], cob = cobyla_comparison(ctx.ik, rec, ctx.truth_mm, cobyla, weights, settings)
        secs["cobyla"] = time.perf_counter() - t0
    ratio = ik_fig.occluded_mpjpe_mm / copy_fig.occluded_mpjpe_mm if copy_fig.occluded_mpjpe_mm else float("nan")
    names = rec.status_names()
    counts = {s: names.count(s) for s in sorted(set(names))}
    t0 = time.perf_counter()
    oracle = correspondence_agreement(ctx.correspondence, ctx.suit, ctx.second)
    secs["match_oracle"] = time.perf_counter() - t0
    flags = ctx.correspondence.flag_summary()
    ev = Evaluation(ik=ik_fig, baselines=baselines, seconds=secs, mode=mode, d_mm=d, ratio_to_copy=float(ratio),
                    ik_ms_per_frame_median=1000.0 * ik_fig.seconds_per_frame_median, status_counts=counts, cobyla=cob,
                    warnings=steps.run_warnings(rig, suit, second, ctx.correspondence)
                    + ((f"match oracle: {oracle.note}",) if oracle.note else ()),
                    gaps=ctx.gaps.summary() if ctx.gaps is not None else {},
                    match_flags=flags, match_oracle=oracle,
                    prior=pose_model_figures(ctx.ik, ctx.truth_mm, d))
    return ev, rec, ctx


def evaluate(suit: Take, second: Take, rig: Rig | str | None = None, *, d_mm: float = 5.0, mode: str = "frame",
             cobyla: int = 0, match_fps: float | None = None, solver: str = "trws") -> Evaluation:
    """Research check: hide the occluded joints of ``second`` (a take with every joint), match,
    reconstruct, and compare with the hidden truth: occluded MPJPE, per-joint errors, visible
    error, infeasible frames, and the copy baseline (plus COBYLA, the paper's solver, on
    ``cobyla`` sampled frames). ``.to_dict()`` is what ``wasou-ik evaluate --json`` prints."""
    return evaluate_pair(suit, second, steps.rig_of(rig), d_mm=d_mm, mode=mode, cobyla=cobyla,
                         match_fps=match_fps, solver=solver)[0]
