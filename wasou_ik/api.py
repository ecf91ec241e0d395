"""The public library API: what ``wasou-ik run`` does, as a handful of typed functions.

::

    from wasou_ik import load_take, load_rig, match_takes, reconstruct, project, run_take
    rig = load_rig("paper25")
    suit = load_take("131_01.bvh", rig=rig).resample(59.94)              # STEP 1 (mm, Z up)
    kimono = load_take("131_02.bvh", rig=rig).resample(59.94).masked(rig.hidden)
    corr = match_takes(suit, kimono, rig)                                # STEP 2: MRF, TRW-S + ICM
    rec = reconstruct(suit, kimono, corr, rig, d_mm=5.0)                 # STEP 3: IK, |X_j - X_j^c| <= d
    labels = project(rec, camera, rig, video_fps=59.94)                  # STEP 4: 2D keypoints
    result = run_take("take.toml")                                       # all of it, with outputs

Every function takes and returns millimetres and frame numbers at a stated rate; bad input raises
:class:`~wasou_ik.errors.InputError` naming the source, the field and the problem.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import InputError
from .rig import Rig, load_rig
from .take import Take, exact_rate

log = logging.getLogger(__name__)


def _rig(rig: Rig | str | None) -> Rig:
    return rig if isinstance(rig, Rig) else load_rig(rig)


def load_take(path: str | Path, rig: Rig | str | None = None, name_map: str | Path | None = None,
              unit: str | None = None, fps: float | None = None) -> Take:
    """STEP 1: read a BVH, C3D, CSV or NPZ take onto ``rig`` (mm, Z up, NaN = missing).

    Thin wrapper of :func:`wasou_ik.io.load_take` (formats, name maps and units are described there).
    """
    from .io import load_take as _load

    return _load(path, rig=rig, name_map=name_map, unit=unit, fps=fps)


def match_takes(suit: Take, kimono: Take, rig: Rig | str | None = None, params: Any = None,
                anchors: Sequence[Any] = (), solver: str = "trws", progress: Any = None) -> Any:
    """STEP 2: which suit moment every kimono frame shows (the paper's MRF, §5-6).

    Matches the visible joints J' of ``rig`` (default ``paper25``: head, wrists, ankles) of the
    two takes, which must be at the same rate. ``params`` is a :class:`matching.MatchParams`
    (default: :meth:`MatchParams.default`, the paper's weights with a first-pass time map);
    ``anchors`` are :class:`matching.Anchor` pins in the takes' frame numbers. Returns a
    :class:`matching.correspondence.Correspondence` whose ``kimono_to_suit`` gives the
    fractional suit frame of every kimono frame.
    """
    import matching

    r = _rig(rig)
    if abs(float(exact_rate(suit.fps)) - float(exact_rate(kimono.fps))) > 1e-9:
        raise InputError(kimono.source or "kimono", "fps",
                         f"takes must be at the same rate to match: suit {suit.fps:g}, kimono {kimono.fps:g} "
                         "(resample one with Take.resample)")
    joints = tuple(j for j in r.visible)
    kwargs: dict[str, Any] = dict(joints=joints, fps=float(suit.fps), suit_first_frame=suit.first_frame,
                                  kimono_first_frame=kimono.first_frame, params=params,
                                  anchors=tuple(anchors), solver=solver)
    if progress is not None and _accepts(matching.match, "progress"):
        kwargs["progress"] = progress
    try:
        return matching.match(suit.select(joints).positions, kimono.select(joints).positions, **kwargs)
    except matching.MatchingInputError as exc:  # carries source/field/problem
        raise InputError(getattr(exc, "source", "matching"), getattr(exc, "field", "input"),
                         getattr(exc, "problem", str(exc))) from None


def _accepts(fn: Any, name: str) -> bool:
    import inspect

    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):  # pragma: no cover
        return False


@dataclass(frozen=True)
class ReconstructionRun:
    """What :func:`reconstruct_full` produced: the actor, the suit fit and the reconstruction."""

    actor: Any
    suit_fit: Any
    reconstruction: Any
    copy_positions_mm: np.ndarray | None = None


def reconstruct(suit: Take, kimono: Take, correspondence: Any, rig: Rig | str | None = None, *,
                actor: Any = None, suit_fit: Any = None, d_mm: float = 5.0, posture_weight: float | None = None,
                mode: str = "frame", progress: Any = None) -> Any:
    """STEP 3: every rig joint of every kimono frame by constrained IK (§7.2).

    For each kimono frame the suit pose at the matched time is translated so the reference
    joints coincide, then joint angles and root change (bone lengths fixed) to minimise the
    visible joints' distance to the kimono measurement subject to ``‖X_j − X_j^c‖ ≤ d_mm`` for
    every visible joint (IPOPT, hard bound; frames where it cannot be met are re-solved without
    it and flagged). ``actor`` defaults to one measured on ``suit``; ``suit_fit`` (the suit
    take's joint angles θ_M) is computed when not given. Returns a
    :class:`wasou_ik.ik.Reconstruction`.
    """
    return reconstruct_full(suit, kimono, correspondence, rig, actor=actor, suit_fit=suit_fit, d_mm=d_mm,
                            posture_weight=posture_weight, mode=mode, progress=progress).reconstruction


def reconstruct_full(suit: Take, kimono: Take, correspondence: Any, rig: Rig | str | None = None, *,
                     actor: Any = None, suit_fit: Any = None, d_mm: float = 5.0,
                     posture_weight: float | None = None, mode: str = "frame",
                     progress: Any = None) -> ReconstructionRun:
    """:func:`reconstruct`, also returning the actor, the suit fit and the copy baseline it used."""
    from .actor.generate import generate_urdf_for_take
    from .actor.model import load_actor

    r = _rig(rig)
    if actor is None:
        actor = load_actor(None, r, text=generate_urdf_for_take(suit, r))
    if suit_fit is None:
        from .actor.suit_fit import fit_suit

        suit_fit = fit_suit(actor, suit)
    rec, ref = _reconstruct_per_frame(actor, suit, suit_fit, kimono, correspondence, r, d_mm, posture_weight,
                                      progress, mode)
    return ReconstructionRun(actor=actor, suit_fit=suit_fit, reconstruction=rec, copy_positions_mm=ref.positions_mm)


def _reconstruct_per_frame(actor: Any, suit: Take, suit_fit: Any, kimono: Take, correspondence: Any, rig: Rig,
                           d_mm: float, posture_weight: float | None, progress: Any = None,
                           mode: str = "frame") -> tuple[Any, Any]:
    """Per-frame IK from the IK package's parts: head-aligned reference poses at the matched suit
    times (:func:`wasou_ik.ik.reference.reference_poses`), then one IPOPT solve per kimono frame
    (:func:`wasou_ik.ik.per_frame.solve_frames`); ``mode="trajectory"`` goes through
    :func:`wasou_ik.ik.evaluate.run_ik` (windows with temporal smoothness)."""
    from .actor.casadi_fk import casadi_fk
    from .ik.layout import q_layout
    from .ik.orientation import align_to_visible
    from .ik.per_frame import FrameSolver, solve_frames
    from .ik.posture import PostureWeights
    from .ik.reference import reference_poses

    fk = casadi_fk(actor)
    layout = q_layout(actor.model)
    kim = kimono.select(list(rig.joints)) if all(j in kimono.joints for j in rig.joints) else kimono
    suit_time = correspondence.suit_time(kimono.frames)
    ref = reference_poses(fk, layout, suit_fit.q, int(suit_fit.frames[0]), suit_time, kim.joint(rig.reference),
                          rig.index(rig.reference), correspondence.offset_mm)
    warning = rig.ik_defaults_warning()
    if warning:
        log.warning("%s", warning)
    weights = PostureWeights.for_rig(rig)
    if posture_weight is not None and posture_weight != 1.0:
        weights = weights.scaled(visible=weights.visible / float(posture_weight))
    solver: Any = FrameSolver(fk, layout, tuple(rig.joints), tuple(rig.visible), weights)
    if progress is not None:
        solver = _Counting(solver, progress)
    targets = kimono.select(list(rig.visible)).positions
    copy = ref  # the copy baseline (head-aligned, §7.1); the IK starts from it re-oriented
    ref = align_to_visible(copy, targets, tuple(rig.joints), tuple(rig.visible), kimono.fps,
                           reference_joint=rig.reference, feet=rig.feet)
    if mode == "frame":
        rec = solve_frames(solver, ref.q, ref.positions_mm, targets, kimono.frames, kimono.fps, d_mm)
        return rec, copy
    from .ik.evaluate import PairContext, run_ik

    ctx = PairContext(rig=rig, actor=actor, fk=fk, layout=layout, suit=suit, second=kim, q_suit=suit_fit.q,
                      correspondence=correspondence, reference=ref, targets_mm=targets,
                      truth_mm=np.array(kim.positions), seconds={}, copy=copy)
    return run_ik(ctx, d_mm=d_mm, mode=mode, weights=weights), copy


class _Counting:
    """A solver proxy that reports every solved frame to ``progress(done)``."""

    def __init__(self, solver: Any, progress: Any) -> None:
        self._solver, self._progress, self._done = solver, progress, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._solver, name)

    def solve(self, *args: Any, **kwargs: Any) -> Any:
        out = self._solver.solve(*args, **kwargs)
        self._done += 1
        self._progress(self._done)
        return out


@dataclass(frozen=True)
class Labels2D:
    """STEP 4 for one camera: pixels and COCO flags of every reconstructed joint per video frame.

    Attributes
    ----------
    labels:
        :class:`wasou_ik.camera.coco.KeypointLabels` (video frame, mocap frame, ``xy``, ``v``).
    projection:
        The :class:`wasou_ik.camera.projection.Projection` of the reconstruction rows used.
    rows:
        Row of the reconstruction for every labelled video frame.
    """

    labels: Any
    projection: Any
    rows: np.ndarray


def project(reconstruction: Any, camera: Any, rig: Rig | str | None = None, *, video_fps: float = 59.94,
            offset_frames: int = 0) -> Labels2D:
    """STEP 4: project every reconstructed joint into the camera's video frames (§8.4).

    Mocap (reconstruction) frame ``m`` at rate ``reconstruction.fps`` is shown on video frame
    ``m · video_fps / fps + offset_frames`` (exact rational arithmetic,
    :class:`wasou_ik.camera.timesync.TimeSync`); each video frame gets the mocap frame nearest in
    time. Points behind the camera or outside the image are not visible (COCO ``v = 0``); hidden
    joints inside the image are ``v = 1``, the kimono's visible joints ``v = 2``.
    """
    from .camera.coco import keypoint_labels
    from .camera.projection import project_points
    from .camera.timesync import TimeSync

    r = _rig(rig)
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


def evaluate(suit: Take, second: Take, rig: Rig | str | None = None, *, d_mm: float = 5.0, mode: str = "frame",
             cobyla: int = 0, **kwargs: Any) -> Any:
    """Research check: hide the occluded joints of ``second`` (a take with every joint), match,
    reconstruct, and compare with the hidden truth: occluded MPJPE, per-joint errors, visible
    error, infeasible frames, and the copy baseline (plus COBYLA, the paper's solver, on
    ``cobyla`` sampled frames). Returns a :class:`wasou_ik.ik.evaluate.Evaluation`
    (``.to_dict()`` is what ``wasou-ik evaluate --json`` prints). Wraps
    :func:`wasou_ik.ik.evaluate.evaluate_pair`."""
    from .ik.evaluate import evaluate_pair

    evaluation, _rec, _ctx = evaluate_pair(suit, second, _rig(rig), d_mm=d_mm, mode=mode, cobyla=cobyla, **kwargs)
    return evaluation


def run_take(config: Any, *, force: bool = False, quiet: bool = True, output: str | Path | None = None) -> Any:
    """Everything for one take pair: STEP 1-4 and every output (see :func:`wasou_ik.pipeline.run_take`)."""
    from .pipeline import run_take as _run

    return _run(config, force=force, quiet=quiet, output=output)
