"""The four STEPs as functions: the one path that ``run``, ``evaluate``, the CLI and the API share.

Layering (``tests/test_layering.py``): ``cli`` → ``pipeline`` / ``evaluation`` → **steps** →
(``io``, ``actor``, ``ik``, ``camera``, ``matching``) → ground (``take``, ``rig``, ``units``,
``errors``). This module owns every rule that the orchestrators used to apply each their own
way:

* **take loading** (STEP 1, :func:`load_side`): read onto the rig, then an explicit crop wins;
  without one, a leading T-pose that the reader detected is dropped (the one T-pose rule);
* **the matching adapter** (:func:`match_takes`): the rig's visible joints present in both takes,
  each at its own rate (the one matching-rate policy is the matcher's own,
  :attr:`matching.MatchParams.rate`, 59.94 fps; :mod:`matching.rate`), with
  :class:`matching.MatchingInputError` translated into :class:`~wasou_ik.errors.InputError`
  naming the take;
* **the IK preparation** (:func:`prepare_ik`): the copy baseline (suit pose at the matched suit
  time, head-aligned, §7.1), re-oriented onto the kimono's visible joints, the targets, and the
  pose model of the actor learned on the suit take with its prediction for every kimono frame
  (:mod:`wasou_ik.ik.prior_term`);
* **the IK** (:func:`solve_ik`): a solver chosen by name behind one seam
  (:mod:`wasou_ik.ik.solver`);
* **projection** (STEP 4, :func:`project`).

Nothing here knows about ground truth: :mod:`wasou_ik.evaluation` measures what these steps
produce.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .errors import InputError, RigMismatchError
from .rig import Rig, load_rig
from .take import Take, exact_rate

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the step packages are imported lazily (fast CLI start)
    from matching import Anchor, Correspondence, MatchParams

    from .actor.model import ActorModel
    from .actor.suit_fit import SuitFit
    from .camera.camera_file import Camera
    from .camera.coco import KeypointLabels
    from .camera.projection import Projection
    from .gap_filling import GapFill, GapLimits
    from .ik.posture import PostureWeights
    from .ik.per_frame import IpoptSettings
    from .ik.prior_term import PosePrior
    from .ik.reference import ReferencePoses
    from .ik.result import Reconstruction
    from .ik.solution import IKProblem, IKSolver

log = logging.getLogger(__name__)

#: Progress callback: called with the number of items done so far, and with the new total as a
#: second argument where the work grows (the re-anchored re-solve of :func:`reanchor`).
ProgressFn = Callable[..., None]


# ---------------------------------------------------------------------------------------- ground
def rig_of(rig: Rig | str | Path | None) -> Rig:
    """A :class:`Rig` from a rig, a shipped name, a TOML path, or ``None`` (paper25)."""
    return rig if isinstance(rig, Rig) else load_rig(rig)


def run_warnings(rig: Rig, suit: Take, kimono: Take, corr: Correspondence) -> tuple[str, ...]:
    """Every way this run is unsure, one line each, for the summary, ``evaluate --json`` and the
    report: the rig's missing IK tables (:meth:`Rig.ik_defaults_warning`) and body roles
    (:meth:`wasou_ik.roles.BodyRoles.warning`), a guessed name map on either take
    (:meth:`Take.map_warning`), the matching's doubtful frames (``FlagSummary.warning``) and its
    weaker diagnostics (``Correspondence.notes``)."""
    from .roles import body_roles

    lines = (rig.ik_defaults_warning(), body_roles(rig).warning(), suit.map_warning(), kimono.map_warning(),
             corr.flag_summary().warning(), *(f"matching: {n}" for n in corr.notes))
    return tuple(w for w in lines if w)


# ---------------------------------------------------------------------------------------- STEP 1
@dataclass(frozen=True)
class TakeOptions:
    """How to read one take file: the one set of take options of every command and take file.

    ``name_map`` is a shipped map name, a TOML path or ``"none"``; ``unit`` the length unit when
    the file does not state it; ``up_axis`` overrides the file's up axis; ``fps`` the file's rate
    when it does not state it; ``frames`` a crop ``[start, stop)`` in the file's own frame numbers
    (either side ``None``: open); ``drop_tpose`` drops a detected leading T-pose when no crop is
    given.
    """

    name_map: str | Path | None = None
    unit: str | None = None
    up_axis: str | None = None
    fps: float | None = None
    frames: tuple[int | None, int | None] | None = None
    drop_tpose: bool = True


def load_side(path: str | Path, rig: Rig | str | Path | None, options: TakeOptions = TakeOptions(), *,
              source: str | Path | None = None, field: str = "frames") -> Take:
    """STEP 1 for one take: read ``path`` onto ``rig`` (mm, Z up, NaN = missing), then crop.

    ``rig`` is a :class:`Rig`, a rig name or TOML path, or ``None`` (paper25; a stored NPZ/CSV
    take on its own joints stays as stored).

    The one T-pose rule: an explicit crop (``options.frames``) wins; without one, the leading
    frames the reader marked as a prepended T-pose are dropped (``options.drop_tpose``). A crop
    outside the take is an :class:`InputError` on the take (or, given ``source``, on that take
    file's ``field``).
    """
    from .io import load_take
    from .io.plausibility import drop_leading_tpose

    take = load_take(path, rig=rig, name_map=options.name_map, unit=options.unit or None,
                     fps=options.fps or None, up_axis=options.up_axis or None)
    if options.frames is not None:
        try:
            return take.crop(*options.frames)
        except InputError as exc:
            if source is None:
                raise
            raise InputError(source, field, exc.problem) from None
    if not options.drop_tpose:
        return take
    cropped = drop_leading_tpose(take)
    if cropped.n_frames != take.n_frames:
        log.info("%s: cropping %d leading T-pose frame(s)", path, take.n_frames - cropped.n_frames)
    return cropped


def require_joints(take: Take, joints: Sequence[str], name: str) -> Take:
    """``take`` restricted to ``joints`` (Z up); :class:`RigMismatchError` naming the missing ones."""
    missing = [j for j in joints if j not in take.joints]
    if missing:
        raise RigMismatchError(take.source or name, "joints", f"lacks rig joints {missing}")
    return take.select(list(joints)).with_up_axis("z")


def hide_occluded(kimono: Take, rig: Rig) -> tuple[Take, Take | None]:
    """The kimono take with the rig's hidden joints J ∖ J' set missing, and the take before
    (kept as ground truth; ``None`` when it measured none of them)."""
    present = [j for j in rig.hidden if j in kimono.joints]
    truth = kimono if present and kimono.select(present).valid.any() else None
    return kimono.masked(present), truth


def at_rate(take: Take, fps: float) -> Take:
    """``take`` resampled to ``fps`` (unchanged when it is already at that exact rate)."""
    return take if exact_rate(take.fps) == exact_rate(fps) else take.resample(fps)


# ---------------------------------------------------------------------------------------- STEP 2
def match_takes(suit: Take, kimono: Take, rig: Rig | str | None = None, params: MatchParams | None = None,
                anchors: Sequence[Anchor] = (), solver: str = "trws", *, fps: float | None = None) -> Correspondence:
    """STEP 2: which suit moment every kimono frame shows (the paper's MRF, §5-6).

    Matches the visible joints J' of ``rig`` present in both takes, each given at its own rate;
    the matcher resamples both to its matching rate (``params.rate``, 59.94 fps; ``fps``
    overrides it). ``params`` is a :class:`matching.MatchParams` (default
    :meth:`MatchParams.default`); ``anchors`` pin pairs in each take's own frame numbers. The
    :class:`matching.Correspondence` speaks each take's own frames
    (``corr.suit_time(kimono.frames)``: fractional suit frames at the suit's rate).
    """
    import matching

    r = rig_of(rig)
    joints = [j for j in r.visible if j in suit.joints and j in kimono.joints]
    if not joints:
        raise InputError(kimono.source or "kimono", "joints",
                         f"no visible joint of rig {r.name} ({', '.join(r.visible)}) is in both takes")
    if fps is not None:
        if not (fps > 0 and math.isfinite(fps)):
            raise InputError("matching", "rate", f"must be a positive frame rate, got {fps!r}")
        params = (params or matching.MatchParams.default()).with_(rate=float(exact_rate(fps)))
    s_m, k_m = suit.select(joints), kimono.select(joints)
    try:
        return matching.match(s_m.positions, k_m.positions, joints=tuple(joints), fps=float(suit.fps),
                              kimono_fps=float(kimono.fps), suit_first_frame=s_m.first_frame,
                              kimono_first_frame=k_m.first_frame, params=params, anchors=tuple(anchors),
                              solver=solver, up_axis=suit.up_axis,
                              reference=r.reference if r.reference in joints else None,
                              mirror_pairs=r.lateral_pairs(joints))
    except matching.MatchingInputError as exc:
        src = {"suit": suit.source or "suit", "kimono": kimono.source or "kimono"}.get(exc.source, exc.source)
        raise InputError(src, exc.field, exc.problem) from None


def suit_as_matched(suit: Take, corr: Correspondence, rig: Rig) -> Take:
    """The suit take as ``corr`` matched it: ``suit`` itself, or, when the kimono take was found to
    be its mirror image (:attr:`matching.Correspondence.mirrored`, the act performed to the other
    side), its mirror image, every joint of every ``(left, right)`` pair of the rig
    (:meth:`Rig.lateral_pairs`) exchanged (:meth:`matching.Correspondence.suit_as_matched`). The
    matched suit times, the alignment and every suit pose the IK copies refer to this take; the
    actor's bone lengths stay those measured on ``suit`` (its left and right limbs may differ)."""
    if not corr.mirrored:
        return suit
    from dataclasses import replace

    from matching.handedness import mirror_permutation

    pairs = [(suit.index(a), suit.index(b)) for a, b in rig.lateral_pairs(suit.joints)]
    perm = mirror_permutation(len(suit.joints), pairs)
    filled = None if suit.filled is None else np.asarray(suit.filled)[:, perm]  # the marks go with their samples
    return replace(suit, positions=corr.suit_as_matched(suit.positions, pairs), filled=filled)


# ---------------------------------------------------------------------------------------- STEP 3
def measure_actor(suit: Take, rig: Rig) -> ActorModel:
    """The actor measured on the suit take (median bone lengths; :mod:`wasou_ik.actor.generate`)."""
    from .actor.generate import generate_urdf_for_take
    from .actor.model import load_actor

    return load_actor(None, rig, text=generate_urdf_for_take(suit, rig))


def fit_suit(actor: ActorModel, suit: Take) -> SuitFit:
    """The suit take's joint angles θ_M(n) on ``actor`` (:func:`wasou_ik.actor.suit_fit.fit_suit`)."""
    from .actor.suit_fit import fit_suit as _fit

    return _fit(actor, suit)


@dataclass(frozen=True)
class IKInput:
    """Everything the IK needs for one kimono take, prepared once (benchmarks rerun the IK on it).

    ``reference`` is the start and posture pose of every kimono frame (the copy pose re-oriented
    onto the visible joints, or the copy pose itself with ``align=False``); ``copy`` the copy
    baseline of §7.1 (suit pose at the matched time, head-aligned); ``targets_mm``
    ``(F, |J'|, 3)`` the kimono's visible joints (NaN = missing); ``frames``/``fps`` the kimono
    frames the IK solves; ``filled`` ``(F, |J'|)`` the gap-filled targets and ``filled_sigma_mm``
    their cross-validated σ (:class:`wasou_ik.gap_filling.GapFill`; soft targets in the IK);
    ``doubtful`` ``(F,)`` bool, the frames whose time map the matching
    flagged (their IK status becomes ``doubtful_ref``); ``prior`` the pose model's prediction of
    the hidden joints (``None``: the IK uses the matched pose alone); ``floor_mm`` ``(H,)`` each
    hidden joint's floor height (:func:`foot_floor`: the feet's lowest in the suit take, lowered
    with the kimono's ankles; :mod:`wasou_ik.ik.floor`; ``None``: no floor); ``suit`` and
    ``suit_fit`` the suit take as matched (:func:`suit_as_matched`) and its fit, which the copy poses
    and the pose model came from.
    """

    rig: Rig
    actor: ActorModel
    fk: object
    layout: object
    reference: ReferencePoses
    copy: ReferencePoses
    targets_mm: np.ndarray
    frames: np.ndarray
    fps: float
    filled: np.ndarray | None = None
    filled_sigma_mm: np.ndarray | None = None
    doubtful: np.ndarray | None = None
    prior: PosePrior | None = None
    floor_mm: np.ndarray | None = None
    suit: Take | None = None
    suit_fit: SuitFit | None = None


def fill_gaps(kimono: Take, rig: Rig, limits: GapLimits, suit: Take | None = None,
              corr: Correspondence | None = None) -> GapFill:
    """Gap filling of the kimono take's visible joints (:mod:`wasou_ik.gap_filling`), in two calls:

    * before matching (no ``corr``): the gaps up to ``limits.spline_max_frames`` by the best of
      the interpolants and (given ``suit``) the window fill from similar moments of the suit take
      and of the take itself (:mod:`wasou_ik.window_fill`), so that the matching sees whole
      trajectories (matching on the gapped take instead cost +8 % on the slow walk and +25 % on
      the dance, README);
    * after matching (``suit`` and ``corr``, ``kimono`` the first call's take): the first call's
      fills of the joints other than the reference are undone and every gap is filled again, now
      with the matched suit motion (carried by the kimono's reference joint) and the window fill
      among the cross-validated candidates of the short gaps, and as the fill of the longer ones up to
      ``limits.pattern_max_frames`` (:func:`wasou_ik.gap_filling.fill_gaps`). The reference joint
      itself is filled in the first call only, never from the matched suit motion: carried by the
      matching's rigid map instead, its fill was 350-530 mm off on ``cmu_slowwalk`` (the two walks
      take different paths), and a wrong head misplaces the whole reference pose and every
      carried pattern; so its interior gaps up to either limit take the interpolants or the
      window fill, its gaps at either end of the take up to ``spline_max_frames`` the window fill
      (a head missing from the first frame left the pose model without an origin and the
      matching without its carrier: +134 % on the slow walk's seed 1 of ``bench_gaps``), longer
      ones stay missing (the IK then aligns those frames by the matching's offset, as before).

    Filled samples are marked in the returned take (:attr:`Take.filled`).
    """
    from .gap_filling import GapFill as GapFillResult
    from .gap_filling import GapLimits as _Limits
    from .gap_filling import merge_sigma as _merge_sigma
    from .gap_filling import fill_gaps as _fill
    from .gap_filling import matched_suit_donor
    from matching.diagnostics import JUMP
    from dataclasses import replace

    from .window_fill import MotionLibrary

    if suit is not None and corr is not None:  # the suit motion as matched (its mirror image, if so)
        suit = suit_as_matched(suit, corr, rig)
    joints = tuple(j for j in rig.visible if j in kimono.joints)
    library = None
    gappy = bool(joints) and not kimono.select(list(joints)).measured.all()  # missing or filled earlier
    if gappy and suit is not None and all(j in suit.joints for j in joints):
        library = MotionLibrary.of_take(suit, joints, kimono.fps)
    if corr is None or suit is None:
        others = tuple(j for j in joints if j != rig.reference)
        out = _fill(kimono, others, _Limits(limits.spline_max_frames, 0), library=library)
        if rig.reference in joints:  # the carrier of the pattern: its gaps up to either limit by spline
            ref_limit = max(limits.spline_max_frames, limits.pattern_max_frames)
            head = _fill(out.take, (rig.reference,), _Limits(ref_limit, 0), library=library)
            out = GapFillResult(take=head.take, gaps=out.gaps + head.gaps, limits=limits,
                                sigma_mm=_merge_sigma(out.sigma_mm, head.sigma_mm))
    else:
        others = tuple(j for j in joints if j != rig.reference)
        donor = matched_suit_donor(suit, corr.suit_time(kimono.frames), others, rig.reference,
                                   kimono.joint(rig.reference), to_kimono=corr.to_kimono_space)
        # the first call's fills of these joints are undone: each gap now chooses, by the same
        # cross-validation, among the interpolants and the matched suit motion
        cols = [kimono.index(j) for j in others]
        pos, fill = np.array(kimono.positions), np.array(kimono.filled_mask)
        undo = np.zeros_like(fill)
        undo[:, cols] = fill[:, cols]
        pos[undo] = np.nan
        # where the time map jumps (> 0.5 s of suit time skipped) the matched suit motion is no pattern
        breaks = corr.flagged(kimono.frames, JUMP)
        out = _fill(replace(kimono, positions=pos, filled=fill & ~undo), others, limits, donor, library=library,
                    donor_breaks=breaks)
    if out.gaps:
        s = out.summary()
        log.info("%s: gap filling: %d spline, %d pattern and %d window samples filled, %d left missing (longest gap "
                 "%d frames)", kimono.source or "kimono", s["spline_samples"], s["pattern_samples"], s["window_samples"],
                 s["missing_samples"],
                 s["longest_unfilled_gap"])
    return out


def prepare_ik(actor: ActorModel, suit: Take, suit_fit: SuitFit, kimono: Take, corr: Correspondence, rig: Rig,
               *, align: bool = True, pose_model: bool = True, gaps: GapFill | None = None) -> IKInput:
    """The one IK preparation: copy poses at the matched suit times, re-oriented (``align``), and
    (``pose_model``) the suit-take pose model's prediction of every kimono frame's hidden joints.
    ``gaps``: the gap filling that made ``kimono`` (:func:`fill_gaps`), whose σ turns the filled
    targets into soft ones (without it, filled targets are held like measured ones).

    When ``corr`` matched the kimono take against the suit take's mirror image
    (:func:`suit_as_matched`), that mirror image is what is copied and learned from: ``suit_fit``
    (of ``suit`` as recorded) is replaced by the fit of the mirror image on the same ``actor``.

    A rig without its IK tables gets one warning line naming the joints and the defaults used."""
    from .actor.casadi_fk import casadi_fk
    from .ik.layout import q_layout
    from .ik.orientation import TrunkSplit, align_to_visible, trunk_legs, trunk_share
    from .ik.reference import reference_poses

    warning = rig.ik_defaults_warning()
    if warning:
        log.warning("%s", warning)
    if corr.mirrored:
        suit = suit_as_matched(suit, corr, rig)
        suit_fit = fit_suit(actor, suit)
        log.info("%s: the kimono take mirrors the suit take: the IK copies and learns from the suit take's "
                    "mirror image (fitted on the same actor)", kimono.source or "kimono")
    fk = casadi_fk(actor)
    layout = q_layout(actor.model)
    ref_i = rig.index(rig.reference)
    copy = reference_poses(fk, layout, suit_fit.q, int(suit_fit.frames[0]), corr.suit_time(kimono.frames),
                           kimono.joint(rig.reference), ref_i, offset_mm=corr.offset_mm,
                           yaw_deg=float(corr.yaw_deg))
    targets = kimono.select(list(rig.visible)).positions
    suit_all = suit.select(list(rig.joints))
    ref = copy
    if align:
        split = None
        if rig.feet is not None:
            share = trunk_share(suit_all.positions, suit_all.fps, tuple(rig.joints), tuple(rig.visible),
                                rig.reference, rig.feet, rig.root)
            log.info("%s: the trunk takes %.2f of the re-orientation's lean (suit take)", kimono.source or "kimono",
                     share)
            split = TrunkSplit(share=share, legs=trunk_legs(rig), fk=fk, layout=layout)
        ref = align_to_visible(copy, targets, tuple(rig.joints), tuple(rig.visible), kimono.fps,
                               reference_joint=rig.reference, feet=rig.feet, split=split)
    filled = kimono.select(list(rig.visible)).filled
    fill_sigma = None if gaps is None or filled is None else gaps.sigma_of(rig.visible)
    prior = None
    if pose_model and rig.hidden:
        from .ik.pose_model import visible_ancestors
        from .ik.prior_term import heading_pair, pose_prior

        kim_vis = kimono.select(list(rig.joints)).masked(list(rig.hidden))  # the truth is never read
        # the pose model learns the act, not a prepended T-pose the reader marked (one such frame
        # on the uncropped slow walk, 250 mm off in the cross-validation, moved its lag choice
        # and doubled its σ; :func:`wasou_ik.io.plausibility.drop_leading_tpose`)
        from .io.plausibility import drop_leading_tpose

        suit_act = drop_leading_tpose(suit).select(list(rig.joints))
        try:
            prior = pose_prior(suit_act.positions, suit_act.fps, kim_vis.positions, kim_vis.fps, ref.positions_mm,
                               targets, tuple(rig.joints), tuple(rig.visible), rig.reference,
                               heading_joints=heading_pair(tuple(rig.joints), tuple(rig.hidden),
                                                           rig.children(rig.root), rig.sides),
                               input_sigma_mm=input_sigma_mm(filled, fill_sigma), sides=rig.sides,
                               origin_candidates=visible_ancestors(tuple(rig.joints), tuple(rig.parents),
                                                                   tuple(rig.visible)))
        except InputError as exc:  # e.g. a suit take too short to learn from: the matched pose alone
            log.warning("no pose model (%s): the IK uses the matched pose alone", exc)
    floor = foot_floor(suit, rig, kimono)
    return IKInput(rig=rig, actor=actor, fk=fk, layout=layout, reference=ref, copy=copy, targets_mm=targets,
                   frames=np.asarray(kimono.frames, dtype=np.int64), fps=float(kimono.fps),
                   filled=filled, filled_sigma_mm=fill_sigma,
                   doubtful=np.asarray(corr.flagged(kimono.frames), bool), prior=prior, floor_mm=floor,
                   suit=suit, suit_fit=suit_fit)


def foot_floor_joints(rig: Rig) -> tuple[str, ...]:
    """The hidden joints of the feet: every joint below a leg's end (the ankle) in the rig's tree,
    found by :func:`wasou_ik.roles.body_roles` (the toes on ``paper25``; none on a rig without legs)."""
    from .roles import FOOT, TOE, body_roles

    seg = body_roles(rig).bone_roles()
    return tuple(j for j in rig.hidden if seg.get(j) in (FOOT, TOE))


def foot_floor(suit: Take, rig: Rig, kimono: Take | None = None) -> np.ndarray | None:
    """``(H,)`` floor height (mm) of each hidden joint, in ``rig.hidden`` order: for the joints of
    the feet (:func:`foot_floor_joints`) the lowest the suit take measured them
    (:func:`wasou_ik.ik.floor.floor_heights`), lowered by as much as the kimono take's visible leg
    ends (the ankles) get lower than the suit's (:func:`wasou_ik.ik.floor.floor_shift_mm`; never
    raised); NaN (no floor) for the others; ``None`` when the rig has no feet below its leg ends."""
    from .ik.floor import floor_heights, floor_shift_mm
    from .roles import body_roles

    feet = foot_floor_joints(rig)
    if not feet:
        return None
    heights = floor_heights(suit.select(list(feet)).positions)
    legs = body_roles(rig).legs
    if kimono is not None and legs is not None:
        ends = [leg.end for leg in legs]
        heights = heights + floor_shift_mm(suit.select(ends).positions, kimono.select(ends).positions)
    by_joint = dict(zip(feet, heights))
    return np.array([by_joint.get(j, np.nan) for j in rig.hidden])


def input_sigma_mm(filled: np.ndarray | None, fill_sigma_mm: np.ndarray | None) -> np.ndarray | None:
    """``(F, V)`` σ of the visible inputs for the pose model: 0 where measured, the fill's σ where
    filled, ``inf`` where filled without one (too few measured stretches to cross-validate; the IK
    gives such targets no weight either); ``None`` when nothing is filled."""
    if filled is None or not np.any(filled):
        return None
    sig = np.full(np.shape(filled), np.inf) if fill_sigma_mm is None else np.asarray(fill_sigma_mm, float)
    return np.where(filled, np.where(np.isfinite(sig), sig, np.inf), 0.0)


def posture_weights(rig: Rig, posture_weight: float | None = None) -> PostureWeights:
    """The rig's posture weights (its ``[posture]`` table), the visible term scaled by ``1 / posture_weight``."""
    from .ik.posture import PostureWeights

    weights = PostureWeights.for_rig(rig)
    if posture_weight is not None and posture_weight != 1.0:
        weights = weights.scaled(visible=weights.visible / float(posture_weight))
    return weights


def solve_ik(ik: IKInput, *, d_mm: float = 5.0, mode: str = "frame", weights: PostureWeights | None = None,
             settings: IpoptSettings | None = None, window: int = 20, overlap: int = 6,
             progress: ProgressFn | None = None, prior: bool = True,
             prior_tau: float | None = None, match_sigma_per_mm: float | None = None) -> Reconstruction:
    """STEP 3 on a prepared take: every rig joint of every kimono frame, visible joints within ``d``.

    ``mode`` names the solver of :mod:`wasou_ik.ik.solver` (``"frame"``: IPOPT per frame;
    ``"trajectory"``: IPOPT over windows of ``window`` frames overlapping by ``overlap``);
    ``weights`` default to the rig's (:func:`posture_weights`); gap-filled targets (``ik.filled``)
    are soft targets with their σ (``ik.filled_sigma_mm``, :func:`wasou_ik.ik.solution.target_weights`)
    and marked in the result. With ``ik.prior``
    the pose-model term of :mod:`wasou_ik.ik.prior_term` joins the objective (``prior=False``: the
    matched pose alone) at scale ``prior_tau`` (``τ_0``, default ``PRIOR_TAU``; the take runs at
    ``τ_0 / √r``, :meth:`~wasou_ik.ik.prior_term.PosePrior.take_tau`), and the reconstruction
    carries ``sigma_mm``: the σ of the hidden joints, the two priors' own σ fused (``κ =
    match_sigma_per_mm``, default ``MATCH_SIGMA_PER_MM``) with the solution's distance from the pose
    model's prediction in quadrature (:meth:`~wasou_ik.ik.prior_term.PosePrior.output_sigma_mm`), 0 on
    the measured visible joints. On the frames whose head
    (the pose model's origin) is a gap fill, the pose model is re-anchored at the first solve's
    head and those frames are solved again (:func:`reanchor`).
    """
    from .ik.prior_term import MATCH_SIGMA_PER_MM
    from .ik.solver import make_solver

    rig = ik.rig
    weights = weights if weights is not None else posture_weights(rig)
    problem = ik_problem(ik, d_mm, prior=prior, prior_tau=prior_tau)
    solver = make_solver(mode, ik.fk, ik.layout, tuple(rig.joints), tuple(rig.visible), weights,
                         settings=settings, window=window, overlap=overlap, progress=progress,
                         shared_prior_shift=problem.has_prior_shift())
    use_prior = ik.prior is not None and prior
    rec = mark_doubtful(solver.reconstruct(problem), ik.doubtful)
    if not use_prior:
        return rec
    from dataclasses import replace

    ik, rec = reanchor(ik, rec, solver, mode, d_mm, prior_tau, progress)

    kappa = MATCH_SIGMA_PER_MM if match_sigma_per_mm is None else float(match_sigma_per_mm)
    sigma = np.full(rec.positions.shape[:2], np.nan)
    hid = [rig.index(j) for j in ik.prior.model.hidden] if ik.prior.model is not None else \
        [rig.index(j) for j in rig.hidden]
    sigma[:, hid] = ik.prior.output_sigma_mm(np.asarray(rec.positions)[:, hid], kappa)
    sigma[:, [rig.index(j) for j in rig.visible]] = np.where(np.isfinite(ik.targets_mm).all(axis=2), 0.0, np.nan)
    sigma[~np.isfinite(rec.positions).all(axis=2)] = np.nan
    return replace(rec, sigma_mm=sigma)


def reanchor(ik: IKInput, rec: Reconstruction, solver: IKSolver, mode: str, d_mm: float, prior_tau: float | None,
             progress: ProgressFn | None = None) -> tuple[IKInput, Reconstruction]:
    """The pose model's origin at the IK's own head, on the frames whose head is a gap fill.

    The pose model predicts the hidden joints from the head (its origin) and the limbs; where the
    head is filled, the fill's error moves every prediction (:mod:`wasou_ik.ik.prior_term`). The
    first solve places the head from the measured wrists and ankles through the skeleton and
    both priors, ``X̂_head = X_head(x^{(1)})``; the prior is predicted again with ``X̂_head`` as
    the origin (still conditioned on as an estimate with the fill's σ,
    :meth:`~wasou_ik.ik.prior_term.PosePrior.reanchored`), and those frames are solved again,
    each from its first solution (``start_q``); every other frame keeps its first solve. This is
    one step of the fixed point ``X_head = X_head(x*(μ(X_head)))``: a second step moves the
    ``bench_gaps`` rise by at most 0.2 points (module docstring of :mod:`.ik.prior_term`).

    In trajectory mode, whose windows couple neighbouring frames, the whole take is solved again
    with the re-anchored prior; COBYLA (the paper's objective, no prior term) is never re-solved.
    In per-frame mode ``progress(done, total)`` counts the re-solved frames after the take's.
    Returns the input with the re-anchored prior and the reconstruction; both unchanged on a take
    without a filled head."""
    from dataclasses import replace

    rig = ik.rig
    head = np.asarray(rec.positions[:, rig.index(rig.reference)], float)
    prior = ik.prior.reanchored(head) if ik.prior is not None and mode != "cobyla" else None
    if prior is None or prior is ik.prior:
        return ik, rec
    again_ik = replace(ik, prior=prior)
    problem = ik_problem(again_ik, d_mm, prior=True, prior_tau=prior_tau)
    n = rec.n_frames
    if mode != "frame":
        again = mark_doubtful(solver.reconstruct(problem), ik.doubtful)
        return again_ik, replace(again, iterations=again.iterations + rec.iterations, seconds=again.seconds + rec.seconds)
    rows = np.flatnonzero(ik.prior.reanchor_rows(head))  # the frames whose prior was predicted again
    sub = replace(problem.subset(rows), start_q=np.asarray(rec.q)[rows])
    solver.progress = None if progress is None else (lambda i: progress(n + i, n + len(rows)))
    again = mark_doubtful(solver.reconstruct(sub), None if ik.doubtful is None else np.asarray(ik.doubtful)[rows])
    return again_ik, rec.with_rows(rows, again)


def ik_problem(ik: IKInput, d_mm: float = 5.0, *, prior: bool = True, prior_tau: float | None = None) -> IKProblem:
    """The :class:`~wasou_ik.ik.solution.IKProblem` that :func:`solve_ik` solves (``prior``:
    with the pose-model term at scale ``prior_tau``, default ``PRIOR_TAU``, when ``ik.prior`` exists)."""
    from .ik.prior_term import PRIOR_TAU
    from .ik.solution import IKProblem

    use_prior = ik.prior is not None and prior
    tau = PRIOR_TAU if prior_tau is None else prior_tau
    return IKProblem(ik.reference.q, ik.reference.positions_mm, ik.targets_mm, ik.frames, ik.fps, d_mm,
                     filled=ik.filled, filled_sigma_mm=ik.filled_sigma_mm,
                     prior_mm=ik.prior.mean_mm if use_prior else None,
                     prior_inv_s=ik.prior.inv_scales(float(tau)) if use_prior else None,
                     floor_mm=ik.floor_mm,
                     prior_shift_var=ik.prior.shift_vars(float(tau)) if use_prior else None)


def mark_doubtful(rec: Reconstruction, doubtful: np.ndarray | None) -> Reconstruction:
    """Frames solved within the bounds (``ok``, ``partial``, ``filled``) whose time map is flagged get
    status ``doubtful_ref``."""
    from dataclasses import replace

    from .ik.result import DOUBTFUL_REFERENCE, FILLED, OK, PARTIAL

    if doubtful is None or not np.any(doubtful):
        return rec
    status = np.array(rec.status)
    status[np.asarray(doubtful, bool) & np.isin(status, (OK, PARTIAL, FILLED))] = DOUBTFUL_REFERENCE
    return replace(rec, status=status)


def check_correspondence(suit: Take, kimono: Take, correspondence: Correspondence) -> None:
    """:class:`InputError` naming the argument unless the types fit and ``correspondence`` was
    built for these takes' rates (a correspondence made at another rate maps frames to the wrong
    times: occluded error rose by 22 % with every frame marked ok)."""
    from matching import Correspondence

    for name, value in (("suit", suit), ("kimono", kimono)):
        if not isinstance(value, Take):
            raise InputError(name, name, f"must be a Take, got {type(value).__name__}")
    if not isinstance(correspondence, Correspondence):
        raise InputError("correspondence", "correspondence",
                         f"must be a matching.Correspondence, got {type(correspondence).__name__}")
    for name, take, fps in (("suit", suit, correspondence.fps), ("kimono", kimono, correspondence.kimono_fps)):
        if exact_rate(float(fps)) != exact_rate(take.fps):
            raise InputError("correspondence", "fps", f"was built for a {name} take at {float(fps):g} fps; the "
                                                      f"{name} take is at {take.fps:g} fps: match the takes at "
                                                      f"the rates they are given")


def reconstruct(suit: Take, kimono: Take, correspondence: Correspondence, rig: Rig | str | None = None, *,
                actor: ActorModel | None = None, suit_fit: SuitFit | None = None, d_mm: float = 5.0,
                posture_weight: float | None = None, mode: str = "frame",
                progress: ProgressFn | None = None) -> Reconstruction:
    """STEP 3: every rig joint of every kimono frame by constrained IK (§7.2).

    For each kimono frame the suit pose at the matched time is translated so the reference
    joints coincide and rotated onto the visible joints; then joint angles and root change (bone
    lengths fixed) to bring the visible joints onto the kimono measurement subject to
    ``‖X_j − X_j^c‖ ≤ d_mm`` for every visible joint (IPOPT, hard bound; frames where it cannot
    be met are re-solved without it and flagged). ``actor`` defaults to one measured on
    ``suit``; ``suit_fit`` (θ_M) is computed when not given.
    """
    check_correspondence(suit, kimono, correspondence)
    if not (isinstance(d_mm, (int, float)) and not isinstance(d_mm, bool) and math.isfinite(d_mm) and d_mm > 0):
        raise InputError("d_mm", "d_mm", f"must be a positive number of millimetres, got {d_mm!r}")
    r = rig_of(rig)
    actor = actor if actor is not None else measure_actor(suit, r)
    suit_fit = suit_fit if suit_fit is not None else fit_suit(actor, suit)
    kim = require_joints(kimono, r.joints, "kimono")
    ik = prepare_ik(actor, suit, suit_fit, kim, correspondence, r)
    return solve_ik(ik, d_mm=d_mm, mode=mode, weights=posture_weights(r, posture_weight), progress=progress)


# ---------------------------------------------------------------------------------------- STEP 4
@dataclass(frozen=True)
class Labels2D:
    """STEP 4 for one camera: pixels and COCO flags of every reconstructed joint per video frame.

    ``labels`` (video frame, mocap frame, ``xy``, ``v``), ``projection`` of the reconstruction
    rows used, ``rows``: the reconstruction row of every labelled video frame.
    """

    labels: KeypointLabels
    projection: Projection
    rows: np.ndarray


def project(reconstruction: Reconstruction, camera: Camera, rig: Rig | str | None = None, *,
            video_fps: float = 59.94, offset_frames: int = 0) -> Labels2D:
    """STEP 4: project every reconstructed joint into the camera's video frames (§8.4).

    Mocap frame ``m`` at ``reconstruction.fps`` is shown on video frame
    ``m · video_fps / fps + offset_frames`` (exact rational arithmetic,
    :class:`wasou_ik.camera.timesync.TimeSync`); each video frame gets the mocap frame nearest in
    time. Points behind the camera or outside the image are not visible (COCO ``v = 0``); hidden
    joints inside the image are ``v = 1``, the kimono's visible joints ``v = 2``.
    """
    from .camera.coco import keypoint_labels
    from .camera.projection import project_points
    from .camera.timesync import TimeSync

    r = rig_of(rig)
    sync = TimeSync.from_fps(reconstruction.fps, video_fps, offset_frames)
    frames = np.asarray(reconstruction.frames, dtype=np.int64)
    pairs = sync.pairs(frames, nearest=True)
    row_of = {int(f): i for i, f in enumerate(frames)}
    rows = np.array([row_of[m] for m, _v in pairs], dtype=np.int64)
    video = np.array([v for _m, v in pairs], dtype=np.int64)
    points = np.asarray(reconstruction.positions)[rows] if len(rows) else np.zeros((0, len(r.joints), 3))
    proj = project_points(points, camera)
    labels = keypoint_labels(proj, reconstruction.joints, r.visible, video, frames[rows] if len(rows) else rows)
    return Labels2D(labels=labels, projection=proj, rows=rows)
