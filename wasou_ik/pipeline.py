"""One take pair from files to labels: STEP 1-4 and every output (``wasou-ik run TAKE.toml``).

:func:`run_take` does, in order:

1. **Takes** (STEP 1): read the suit and kimono takes onto the rig (or generate them,
   ``[synthetic]``), drop a prepended T-pose, crop (``frames``, in each file's own numbering),
   resample both to the common rate (``[timing] fps``; the paper brought the joint data to the
   video's 59.94 fps), and, with ``kimono.hide = "occluded"``, hide the joints J \\ J' of the
   kimono take, keeping them as ground truth.
2. **Actor**: the URDF given, the shipped default, or one measured on the suit take; the suit
   take's joint angles θ_M(n) are fitted frame by frame.
3. **Matching** (STEP 2): the MRF correspondence of the visible joints (TRW-S + ICM or DP).
4. **IK** (STEP 3): every rig joint of every kimono frame, visible joints within ``d``.
5. **Cameras** (STEP 4): per camera, projection of every reconstructed joint into its video
   frames, COCO labels, per-frame CSV and a few overlays.
6. **Outputs**: ``correspondence.npz``, ``reconstruction.{npz,csv,bvh,c3d}``, ``actor.urdf``,
   ``cameras/<name>/{camera.json,keypoints.json,labels.csv,labels_3d.json,labels_3d.npz,coco17/,h36m17/,
   keypoint_meta.json,frames/,overlays/}`` (:mod:`wasou_ik.camera.dataset`), ``report.html``,
   ``summary.json`` (the numbers; deterministic) and ``timings.json`` (wall times).

Everything is computed first and written into a temporary folder that replaces the output folder
only when complete (:func:`wasou_ik.atomic.atomic_dir`): a crash or Ctrl-C leaves no
half-written result, and an existing output folder is kept unless ``force``. The same take file
gives the same outputs: every number in ``summary.json`` and every array is a deterministic
function of the inputs (wall times live only in ``timings.json``).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from . import steps
from .jsonable import jsonable
from .run_summary import RunSummary
from .atomic import atomic_dir, atomic_file, claim_output
from .camera.coco import frame_file_name
from .config import CameraSection, TakeConfig, load_config
from .errors import InputError, WasouError
from .progress import Progress
from .rig import Rig, load_rig
from .take import Take

if TYPE_CHECKING:
    from matching import Anchor, Correspondence, MatchParams

    from .actor.model import ActorModel
    from .actor.suit_fit import SuitFit
    from .camera.camera_file import Camera
    from .camera.coco import KeypointLabels
    from .camera.self_occlusion import CapsuleProxy
    from .ik.result import Reconstruction

log = logging.getLogger("wasou_ik.pipeline")


# ---------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class PreparedTakes:
    """The two takes at the common rate, ready for matching.

    ``truth`` is the kimono take with every joint (when the hidden joints were hidden by the
    pipeline or generated), ``true_suit_frame`` the true time map (synthetic data only).
    """

    suit: Take
    kimono: Take
    truth: Take | None = None
    true_suit_frame: np.ndarray | None = None
    true_offset_mm: np.ndarray | None = None
    urdf_path: str | None = None
    true_yaw_deg: float | None = None


@dataclass(frozen=True)
class CameraResult:
    """STEP 4 for one camera: its labels, and the reconstruction row of every labelled video frame."""

    name: str
    camera: Camera
    labels: KeypointLabels
    rows: np.ndarray
    video_fps: float
    overlay_frames: tuple[int, ...] = ()


@dataclass(frozen=True)
class RunResult:
    """What :func:`run_take` did.

    Attributes
    ----------
    name:
        The take pair's name.
    output:
        The output folder (complete).
    summary:
        The numbers of the run, typed (:class:`wasou_ik.run_summary.RunSummary`;
        ``summary.as_dict()`` is the content of ``summary.json``).
    seconds:
        Wall time per stage in seconds (the content of ``timings.json``).
    """

    name: str
    output: Path
    summary: RunSummary
    seconds: Mapping[str, float] = field(default_factory=dict)

    @property
    def report(self) -> Path:
        """The HTML report."""
        return self.output / "report.html"


# ---------------------------------------------------------------------------------------- STEP 1
def _rig_of(cfg: TakeConfig) -> Rig:
    ref = cfg.rig.name
    path = cfg.resolve(ref)
    return load_rig(path if (ref.endswith(".toml") or path.exists()) else ref)


def _load_side(cfg: TakeConfig, side: str, rig: Rig) -> Take:
    sec = getattr(cfg, side)
    name_map: str | Path | None = None
    if sec.name_map:
        p = cfg.resolve(sec.name_map)
        name_map = p if (sec.name_map.endswith(".toml") or p.exists()) else sec.name_map
    frames = (sec.frames[0], sec.frames[1]) if sec.frames is not None else None
    options = steps.TakeOptions(name_map=name_map, unit=sec.unit or None, up_axis=sec.up_axis or None,
                                fps=sec.fps or None, frames=frames, drop_tpose=sec.drop_tpose)
    return steps.load_side(cfg.resolve(sec.path), rig, options, source=cfg.source, field=f"{side}.frames")


def common_rate(cfg: TakeConfig, suit: Take, kimono: Take) -> float:
    """The rate IK and labels run at: ``[timing] fps``, or the lower of the takes' rates."""
    return float(cfg.timing.fps) if cfg.timing.fps > 0 else float(min(suit.fps, kimono.fps))


def prepare_takes(cfg: TakeConfig, rig: Rig) -> PreparedTakes:
    """STEP 1: load (or generate), crop, resample and hide (see the module docstring)."""
    if cfg.synthetic is not None:
        from .synthetic import make_pair

        s = cfg.synthetic
        pair = make_pair(seed=s.seed, seconds=s.seconds, mocap_fps=s.mocap_fps, warp=s.warp,
                         offset_mm=tuple(s.offset_mm), noise_mm=s.noise_mm, rig=rig, turn_deg=s.turn_deg,
                         style=s.style)
        suit, kimono, truth = pair.suit, pair.kimono, pair.kimono_truth
        fps = common_rate(cfg, suit, kimono)
        ratio = fps / suit.fps
        suit_r, kim_r, truth_r = steps.at_rate(suit, fps), steps.at_rate(kimono, fps), steps.at_rate(truth, fps)
        # true suit frame (at the common rate) of each resampled kimono frame
        src_rows = truth_r.frames / ratio - truth.first_frame
        true_map = np.interp(src_rows, np.arange(truth.n_frames), pair.true_suit_frame) * ratio
        return PreparedTakes(suit_r, kim_r, truth_r, true_map, pair.offset_mm, pair.urdf_path, pair.turn_deg)
    suit = _load_side(cfg, "suit", rig)
    kimono = _load_side(cfg, "kimono", rig)
    fps = common_rate(cfg, suit, kimono)
    suit, kimono = steps.at_rate(suit, fps), steps.at_rate(kimono, fps)
    truth = None
    if cfg.kimono.hide == "occluded":
        kimono, truth = steps.hide_occluded(kimono, rig)
    return PreparedTakes(suit, kimono, truth)


# ---------------------------------------------------------------------------------------- STEP 2-3
def _actor(cfg: TakeConfig, prepared: PreparedTakes, rig: Rig) -> tuple[ActorModel, str, str]:
    """The actor model, its URDF text, and where it came from."""
    from .actor.model import default_urdf_path, load_actor

    choice = cfg.actor.urdf
    if choice == "measure":
        actor = steps.measure_actor(prepared.suit, rig)
        return actor, actor.urdf_text, "measured from the suit take"
    path = default_urdf_path() if choice == "default" else cfg.resolve(choice)
    actor = load_actor(path, rig)
    return actor, actor.urdf_text, str(choice if choice != "default" else "default (actor25)")


def _match_params(cfg: TakeConfig) -> tuple[MatchParams, tuple[Anchor, ...]]:
    """The take file's matching settings: its preset with the keys it sets, and its anchors."""
    from matching import Anchor, MatchingInputError

    try:
        params = cfg.matching.params()
    except MatchingInputError as exc:
        raise InputError(cfg.source, f"matching.{exc.field}", exc.problem) from None
    anchors = tuple(Anchor(str(a["joint"]), int(a["suit_frame"]), int(a["kimono_frame"])) for a in cfg.matching.anchors)
    return params, anchors


# ---------------------------------------------------------------------------------------- STEP 4
def _camera(cfg: TakeConfig, sec: CameraSection, kimono: Take) -> Camera:
    from .camera.camera_file import load_camera

    if sec.file:
        return load_camera(cfg.resolve(sec.file))
    from .camera.synthetic import synthetic_camera
    from .synthetic import performance_centre_mm

    target = performance_centre_mm(kimono)
    # the camera sits at target + d·(cos e cos a, cos e sin a, sin e): height h means sin e = (h − z_T) / d
    elevation = float(np.degrees(np.arcsin(np.clip((sec.height_mm - target[2]) / sec.distance_mm, -0.98, 0.98))))
    return synthetic_camera(target, sec.distance_mm, tuple(sec.image_size), fov_deg=sec.fov_deg,
                            azimuth_deg=sec.azimuth_deg, elevation_deg=elevation, up_axis="z")


def _frame_image(cfg: TakeConfig, sec: CameraSection, video_frame: int, size: tuple[int, int]) -> np.ndarray:
    """The video frame as a BGR image from ``images`` (the one naming rule: the last number in the
    file name is the video frame, :func:`wasou_ik.camera.export.image_files`), or a grey canvas."""
    import cv2

    from .camera.export import image_files

    if sec.images:
        p = image_files(cfg.resolve(sec.images)).get(int(video_frame))
        if p is not None:
            img = cv2.imread(str(p), cv2.IMREAD_COLOR)
            if img is not None:
                return img
    img = np.full((size[1], size[0], 3), 235, np.uint8)
    cv2.putText(img, f"video frame {video_frame}", (12, size[1] - 14), cv2.FONT_HERSHEY_SIMPLEX, 0.6,
                (90, 90, 90), 1, cv2.LINE_AA)
    return img


def _overlay_images(cfg: TakeConfig, sec: CameraSection, cam: CameraResult, rig: Rig, rec: Reconstruction,
                    suit_at_kimono: np.ndarray, kimono: Take) -> list[tuple[int, str, np.ndarray]]:
    """Fig. 9 style overlays for ``cam.overlay_frames`` (indices into the camera's labels)."""
    from .camera.overlay import BLUE, GREEN, RED, Layer, render_overlay
    from .camera.projection import project_points

    out = []
    labels = cam.labels
    measured_joints = np.array([j in rig.visible for j in rig.joints])  # blue layer: visible joints only
    for k in cam.overlay_frames:
        row = int(cam.rows[k])
        vf = int(labels.video_frames[k])
        img = _frame_image(cfg, sec, vf, cam.camera.image_size)
        p_rec = project_points(np.asarray(rec.positions[row]), cam.camera)
        p_suit = project_points(suit_at_kimono[row], cam.camera)
        p_meas = project_points(np.asarray(kimono.positions[row]), cam.camera)
        layers = [Layer(p_suit.xy, p_suit.visible, GREEN, "suit (matched, aligned)"),
                  Layer(p_rec.xy, p_rec.visible, RED, "reconstruction"),
                  Layer(p_meas.xy, p_meas.visible & measured_joints, BLUE, "measured visible joints")]
        img = render_overlay(img, layers, rig.edges)
        out.append((vf, f"video frame {vf} (kimono frame {int(rec.frames[row])})", img))
    return out


# ---------------------------------------------------------------------------------------- run
def run_take(config: TakeConfig | str | Path, *, force: bool = False, quiet: bool = True,
             output: str | Path | None = None, progress: Progress | None = None) -> RunResult:
    """Run one take file (or a :class:`TakeConfig`) end to end; see the module docstring.

    ``output`` overrides the take file's output folder. Raises :class:`InputError` for bad input
    (before anything is written) and :class:`WasouError` when a stage fails.
    """
    cfg = config if isinstance(config, TakeConfig) else load_config(config)
    out_dir = Path(output) if output is not None else cfg.output_dir
    claim = claim_output(out_dir, inputs=cfg.input_paths(), force=force)  # before any work; held to the end
    progress = progress or Progress(quiet=quiet)
    seconds: dict[str, float] = {}
    t_all = time.perf_counter()

    def timed(name: str, t0: float) -> None:
        seconds[name] = round(time.perf_counter() - t0, 4)

    rig = _rig_of(cfg)
    t0 = time.perf_counter()
    with progress.stage("takes"):
        prepared = prepare_takes(cfg, rig)
    timed("takes", t0)
    suit, kimono = prepared.suit, prepared.kimono
    progress.info("%s: suit %d frames, kimono %d frames at %.5g fps", cfg.title, suit.n_frames, kimono.n_frames,
                  suit.fps)

    t0 = time.perf_counter()
    with progress.stage("actor + suit fit", total=suit.n_frames, unit="frame"):
        actor, urdf_text, actor_source = _actor(cfg, prepared, rig)
        suit_fit = steps.fit_suit(actor, suit)
    timed("suit_fit", t0)

    params, anchors = _match_params(cfg)
    from .gap_filling import GapLimits

    limits = GapLimits(cfg.gaps.spline_max_frames, cfg.gaps.pattern_max_frames)
    t0 = time.perf_counter()
    with progress.stage("matching", total=params.iterations, unit="iter") as st:
        filled = steps.fill_gaps(kimono, rig, limits, suit)  # short gaps before the matching
        corr = steps.match_takes(suit, filled.take, rig, params=params, anchors=anchors, solver=cfg.matching.solver)
        st.set(int(corr.iterations), int(corr.iterations))  # the matcher reports no progress of its own
        filled = filled.then(steps.fill_gaps(filled.take, rig, limits, suit, corr))  # longer: matched suit motion
    timed("matching", t0)

    t0 = time.perf_counter()
    with progress.stage("IK", total=kimono.n_frames, unit="frame") as st:
        ik = steps.prepare_ik(actor, suit, suit_fit, steps.require_joints(filled.take, rig.joints, "kimono"), corr,
                              rig, gaps=filled)
        rec = steps.solve_ik(ik, d_mm=cfg.ik.d_mm, mode=cfg.ik.mode,
                             weights=steps.posture_weights(rig, cfg.ik.posture_weight), progress=st.callback)
    timed("ik", t0)

    # the suit pose at each kimono frame's matched time (copy baseline, green overlay layer)
    copy_pos = ik.copy.positions_mm

    t0 = time.perf_counter()
    cams: list[CameraResult] = []
    overlays: dict[str, list[tuple[int, str, np.ndarray]]] = {}
    from .camera.dataset import camera_labels
    from .camera.self_occlusion import capsule_proxy

    proxy = capsule_proxy(rig, actor.bone_lengths_mm())  # the actor's body for the self-occlusion test
    with progress.stage("projection", total=len(cfg.camera), unit="camera") as st:
        for i, sec in enumerate(cfg.camera):
            name = cfg.camera_name(i)
            camera = _camera(cfg, sec, kimono)
            lab = steps.project(rec, camera, rig, video_fps=sec.video_fps, offset_frames=sec.offset_frames)
            labels, _proj, _occ = camera_labels(camera, rig, np.asarray(rec.positions)[lab.rows],
                                                lab.labels.video_frames, lab.labels.mocap_frames, proxy)
            n = len(lab.rows)
            picks = tuple(sorted({int(round(x)) for x in np.linspace(0, n - 1, cfg.outputs.overlays + 2)[1:-1]})) \
                if n and cfg.outputs.overlays else ()
            cam = CameraResult(name, camera, labels, lab.rows, sec.video_fps, picks)
            cams.append(cam)
            overlays[name] = _overlay_images(cfg, sec, cam, rig, rec, copy_pos, kimono)
            st.update()
    timed("projection", t0)

    summary = build_summary(cfg, rig, prepared, actor, actor_source, suit_fit, corr, rec, copy_pos, cams,
                            gaps=filled.summary())

    t0 = time.perf_counter()
    with progress.stage("outputs"):
        with atomic_dir(out_dir, force=force, inputs=cfg.input_paths(), claim=claim) as tmp:
            write_outputs(tmp, cfg, rig, prepared, actor, urdf_text, corr, rec, cams, overlays, summary, copy_pos)
            seconds["total"] = round(time.perf_counter() - t_all, 4)
            with atomic_file(tmp / "timings.json") as p:
                p.write_text(json.dumps(seconds, indent=2), encoding="utf-8")
    timed("outputs", t0)
    seconds["total"] = round(time.perf_counter() - t_all, 4)
    progress.info("%s: done in %.1f s; report: %s", cfg.title, seconds["total"], out_dir / "report.html")
    return RunResult(cfg.title, out_dir, RunSummary.from_dict(summary), dict(seconds))


# ---------------------------------------------------------------------------------------- summary
def build_summary(cfg: TakeConfig, rig: Rig, prepared: PreparedTakes, actor: ActorModel, actor_source: str,
                  suit_fit: SuitFit, corr: Correspondence, rec: Reconstruction, copy_pos: np.ndarray, cams: list[CameraResult],
                  gaps: dict[str, int] | None = None) -> dict:
    """The numbers of the run (the content of ``summary.json``; no wall times: deterministic);
    ``gaps``: what gap filling did (:meth:`wasou_ik.gap_filling.GapFill.summary`)."""
    from .ik.result import STATUS_LEGEND

    suit, kimono = prepared.suit, prepared.kimono
    err = np.asarray(rec.visible_error_mm, float)
    present = np.isfinite(err)
    with np.errstate(all="ignore"):
        worst = np.where(present.any(axis=1), np.nanmax(np.where(present, err, -np.inf), axis=1), np.nan)
    solved = np.isfinite(worst)
    within = rec.within_bound()
    status = np.asarray(rec.status)
    s: dict[str, Any] = {
        "name": cfg.title,
        "status": "ok",
        "rig": rig.name,
        "fps": float(suit.fps),
        "suit": {"source": suit.source, "frames": [int(suit.first_frame), int(suit.first_frame + suit.n_frames)]},
        "kimono": {"source": kimono.source,
                   "frames": [int(kimono.first_frame), int(kimono.first_frame + kimono.n_frames)]},
        "visible_joints": list(rig.visible),
        "warnings": list(steps.run_warnings(rig, suit, kimono, corr)),
        "actor": {"urdf": actor_source, "bone_length_mm": actor.bone_lengths_mm()},
        "suit_fit": _fit_summary(suit_fit),
        "matching": corr.summary(),
        "ik": {
            "d_mm": float(rec.d_mm), "mode": getattr(rec, "mode", cfg.ik.mode), "frames": int(rec.n_frames),
            "status_counts": {name: int(np.sum(status == code)) for code, name in STATUS_LEGEND.items()},
            "infeasible_frames": int(np.sum(status == 2)),
            "ik_flagged_frames": int(rec.ik_flagged.sum()),
            "match_doubtful_frames": int(rec.match_doubtful.sum()),
            "visible_within_d_fraction": float(within.sum() / max(1, solved.sum())),
            "visible_max_mm": float(np.nanmax(worst)) if solved.any() else float("nan"),
            "visible_median_mm": float(np.nanmedian(err)) if present.any() else float("nan"),
            "filled_frames": int(rec.filled_frames.sum()),
            "filled_sigma_mm_median": (float(np.nanmedian(rec.filled_sigma_mm)) if rec.filled_sigma_mm is not None
                                       and np.isfinite(rec.filled_sigma_mm).any() else None),
        },
        "gaps": dict(gaps or {}),
        "cameras": {c.name: {"video_fps": c.video_fps, "image_size": list(c.camera.image_size),
                             "video_frames": int(len(c.rows)),
                             "labelled_keypoints": int(np.sum(np.asarray(c.labels.v) > 0)),
                             "visible_keypoints": int(np.sum(np.asarray(c.labels.v) == 2))}
                    for c in cams},
    }
    if prepared.true_suit_frame is not None:
        k2s = corr.suit_time(kimono.frames)
        e = np.abs(k2s - prepared.true_suit_frame)
        s["matching"]["time_map_error_frames"] = {"median": float(np.median(e)), "max": float(np.max(e)),
                                                  "within_2": float(np.mean(e <= 2.0))}
    if prepared.true_offset_mm is not None:
        s["matching"]["true_offset_mm"] = np.asarray(prepared.true_offset_mm, float).tolist()
    if prepared.true_yaw_deg is not None:
        s["matching"]["true_yaw_deg"] = float(prepared.true_yaw_deg)
    if prepared.truth is not None:
        from .evaluation.metrics import occluded_mpjpe, per_joint_mm

        hidden = tuple(j for j in rig.hidden if j in prepared.truth.joints)
        truth = prepared.truth.select(list(rec.joints)).positions
        per = per_joint_mm(rec.positions, truth, rec.joints, hidden)
        base = per_joint_mm(copy_pos, truth, rec.joints, hidden)
        mp, bp = occluded_mpjpe(rec.positions, truth, rec.joints, hidden), occluded_mpjpe(copy_pos, truth, rec.joints, hidden)
        s["ground_truth"] = {"occluded_mpjpe_mm": mp, "per_joint_mm": per,
                             "copy_baseline": {"occluded_mpjpe_mm": bp, "per_joint_mm": base},
                             "ratio_to_copy": mp / bp if bp > 0 else float("nan")}
    return jsonable(s, 3)


def _fit_summary(fit: SuitFit) -> dict:
    """Suit-fit residuals: the worst joint's median and the overall maximum (mm), frames fitted."""
    med = [v for v in fit.residual_median_mm.values() if np.isfinite(v)]
    mx = [v for v in fit.residual_max_mm.values() if np.isfinite(v)]
    return {"residual_median_mm_worst_joint": max(med) if med else float("nan"),
            "residual_max_mm": max(mx) if mx else float("nan"),
            "frames_fitted": int(np.sum(fit.ok)), "frames": int(len(fit.ok))}


# ---------------------------------------------------------------------------------------- outputs
def correspondence_figures(folder: Path, prepared: PreparedTakes, corr: Correspondence, rig: Rig) -> list:
    """Fig. 6/7 per visible joint and the time map, drawn by :mod:`matching.figures` into
    ``folder`` (``correspondence_<joint>.png``, ``time_map.png``); returned as report sections. The
    suit trajectories are the suit take as matched (its mirror image when the kimono take mirrors it)."""
    from matching.figures import plot_joint, plot_time_map

    from .report import ReportSection

    folder.mkdir(parents=True, exist_ok=True)
    suit, kimono = steps.suit_as_matched(prepared.suit, corr, rig), prepared.kimono
    s_rows = np.asarray(corr.suit_frames) - suit.first_frame
    k_rows = np.asarray(corr.kimono_frames) - kimono.first_frame
    truth = None
    if prepared.true_suit_frame is not None:
        truth = np.interp(corr.kimono_frames, kimono.frames, prepared.true_suit_frame)
    joints = []
    for joint in corr.joints:
        with atomic_file(folder / f"correspondence_{joint}.png") as p:
            plot_joint(suit.joint(joint)[s_rows], kimono.joint(joint)[k_rows], corr, joint, p)
            joints.append((joint, p.read_bytes()))
    with atomic_file(folder / "time_map.png") as p:
        plot_time_map(corr, p, truth=truth)
        time_map = p.read_bytes()
    return [
        ReportSection("Correspondence (Fig. 6/7)",
                      "Per visible joint: suit trajectory (black) and kimono trajectory (white, shifted by the "
                      "estimated rigid offset); a line from every suit sample to the kimono sample its MRF node is "
                      "labelled with, coloured by suit frame.", images=tuple(joints)),
        ReportSection("Time map", "Fractional suit frame of every kimono frame (the dense map) and the MRF labels "
                      "of every visible joint" + (", with the true map of the generated data (red, dashed)."
                                                  if truth is not None else "."), time_map),
    ]


def _rows_of(rec: Reconstruction, take: Take | None) -> np.ndarray | None:
    """``(F, J, 3)`` positions of ``take`` on the reconstruction's frames and joints (NaN where absent)."""
    if take is None:
        return None
    out = np.full(np.asarray(rec.positions).shape, np.nan)
    row = {int(f): i for i, f in enumerate(take.frames)}
    cols = [(k, take.joints.index(j)) for k, j in enumerate(rec.joints) if j in take.joints]
    for i, f in enumerate(rec.frames):
        r = row.get(int(f))
        if r is not None:
            for k, c in cols:
                out[i, k] = take.positions[r, c]
    return out


#: At most this many frames of a synthetic camera are drawn (and listed in its COCO file).
SYNTHETIC_FRAMES = 100


def _camera_frames(cfg: TakeConfig, sec: CameraSection, cam: CameraResult, cdir: Path, rig: Rig, rec: Reconstruction,
                   proxy: CapsuleProxy) -> tuple[list[str], np.ndarray]:
    """Image file name of every labelled video frame and the rows that have an image.

    A camera with ``images``: the frames whose file exists there. A synthetic camera: up to
    :data:`SYNTHETIC_FRAMES` evenly spread frames, drawn as the actor's capsule proxy into
    ``cdir/frames`` (:mod:`wasou_ik.camera.proxy_render`). A camera file without images: every
    labelled frame, named by the frame rule for frames the user extracts from the video.
    """
    import cv2

    from .camera.export import image_files

    vf = [int(v) for v in cam.labels.video_frames]
    rule = [frame_file_name(v) for v in vf]
    if sec.images:
        files = image_files(cfg.resolve(sec.images))
        return [files[v].name if v in files else r for v, r in zip(vf, rule)], \
            np.array([k for k, v in enumerate(vf) if v in files], np.int64)
    if sec.file:
        return rule, np.arange(len(vf), dtype=np.int64)
    from .camera.proxy_render import render_proxy

    rows = np.unique(np.round(np.linspace(0, len(vf) - 1, min(SYNTHETIC_FRAMES, len(vf)))).astype(np.int64)) \
        if vf else np.zeros(0, np.int64)
    (cdir / "frames").mkdir(parents=True, exist_ok=True)
    pos = np.asarray(rec.positions)
    for k in rows:
        img = render_proxy(pos[cam.rows[k]], cam.camera, rig, proxy)
        ok, buf = cv2.imencode(".png", img)
        if not ok:
            raise WasouError(f"{cdir}: could not encode a frame PNG")
        with atomic_file(cdir / "frames" / rule[k]) as p:
            p.write_bytes(buf.tobytes())
    return rule, rows


def write_outputs(folder: Path, cfg: TakeConfig, rig: Rig, prepared: PreparedTakes, actor: ActorModel, urdf_text: str,
                  corr: Correspondence, rec: Reconstruction, cams: list[CameraResult],
                  overlays: dict[str, list[tuple[int, str, np.ndarray]]], summary: dict,
                  copy_pos: np.ndarray | None = None) -> None:
    """Write every output of the run into ``folder`` (a temporary folder, see :func:`run_take`).

    ``reconstruction.npz`` also carries, for review (``wasou-ik view``), ``suit_positions`` (the
    matched suit pose, ``copy_pos``), ``measured_positions`` (the kimono take) and, with ground
    truth, ``truth_positions``, all on the reconstruction's frames and joints.
    """
    import cv2

    from .camera.camera_file import save_camera
    from .camera.dataset import write_camera_dataset
    from .camera.self_occlusion import capsule_proxy
    from .ik import export

    with atomic_file(folder / "actor.urdf") as p:
        p.write_text(urdf_text, encoding="utf-8")
    # the correspondence without its wall time (deterministic bytes apart from the zip dates)
    with atomic_file(folder / "correspondence.npz") as p:
        dataclasses.replace(corr, seconds=0.0).save(p)
    truth = _rows_of(rec, prepared.truth)
    review = {"measured_positions": _rows_of(rec, prepared.kimono)}
    if copy_pos is not None:
        review["suit_positions"] = np.asarray(copy_pos, float)
    if truth is not None:
        review["truth_positions"] = truth
    o = cfg.outputs
    if o.npz:
        export.write_npz(rec, folder / "reconstruction.npz", **review)
    if o.csv:
        export.write_csv(rec, folder / "reconstruction.csv")
    if o.c3d:
        export.write_c3d(rec, folder / "reconstruction.c3d")
    if o.bvh:
        export.write_bvh(rec, actor, folder / "reconstruction.bvh")
    proxy = capsule_proxy(rig, actor.bone_lengths_mm())
    sigma = getattr(rec, "sigma_mm", None)
    overlay_pngs: list[tuple[str, bytes]] = []
    per_camera = max(2, 4 // max(1, len(cams)))  # the report shows about four overlays in all
    for i, cam in enumerate(cams):
        items = overlays.get(cam.name, [])
        shown = {int(i) for i in np.round(np.linspace(0, len(items) - 1, min(per_camera, len(items))))} \
            if items else set()
        cdir = folder / "cameras" / cam.name
        cdir.mkdir(parents=True, exist_ok=True)
        save_camera(cam.camera, cdir / "camera.json")
        if o.coco:
            names, image_rows = _camera_frames(cfg, cfg.camera[i], cam, cdir, rig, rec, proxy)
            write_camera_dataset(cdir, cam.camera, rig, np.asarray(rec.positions)[cam.rows], cam.labels.video_frames,
                                 cam.labels.mocap_frames, file_names=names, image_rows=image_rows, proxy=proxy,
                                 sigma_mm=None if sigma is None else np.asarray(sigma)[cam.rows],
                                 description=f"wasou-ik labels: {cfg.title}, camera {cam.name}")
        for k, (vf, caption, img) in enumerate(items):
            ok, buf = cv2.imencode(".png", img)
            if not ok:
                raise WasouError(f"{cdir}: could not encode an overlay PNG")
            (cdir / "overlays").mkdir(exist_ok=True)
            with atomic_file(cdir / "overlays" / frame_file_name(vf)) as p:
                p.write_bytes(buf.tobytes())
            if k in shown:
                overlay_pngs.append((f"{cam.name}: {caption}", buf.tobytes()))
    from .report import build_report, match_flag_masks

    figures = correspondence_figures(folder / "figures", prepared, corr, rig)
    html = build_report(rec, summary, figures, overlay_pngs, edges=rig.edges, hidden=rig.hidden, truth_mm=truth,
                        suit_mm=copy_pos, match_flags=match_flag_masks(corr, rec.frames), rig=rig)
    with atomic_file(folder / "report.html") as p:
        p.write_text(html, encoding="utf-8")
    with atomic_file(folder / "summary.json") as p:
        p.write_text(json.dumps(summary, indent=2, sort_keys=False), encoding="utf-8")
