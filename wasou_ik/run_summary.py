"""Typed results of a take-file run: what ``summary.json`` says, as frozen dataclasses.

:class:`RunSummary` is :attr:`wasou_ik.pipeline.RunResult.summary`: the headline figures as
typed fields (:class:`IKFigures`, :class:`TruthFigures`, one :class:`CameraFigures` per camera)
and :meth:`RunSummary.as_dict`, the whole ``summary.json`` document (every section, numbers
rounded to micrometres, NaN as ``null``). :class:`OutcomeFigures` is the batch table's row
(:attr:`wasou_ik.batch.TakeOutcome.figures`). A figure the run could not compute is ``None``.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field
from typing import Mapping

#: JSON-ready data (what :func:`wasou_ik.jsonable.jsonable` returns).
JsonValue = object


def _float(x: object) -> float | None:
    return None if x is None else float(x)


@dataclass(frozen=True)
class IKFigures:
    """``summary.json`` ``ik``: STEP 3 over the kimono frames (mm)."""

    frames: int
    d_mm: float
    mode: str
    infeasible_frames: int
    ik_flagged_frames: int
    match_doubtful_frames: int
    filled_frames: int
    visible_within_d_fraction: float | None
    visible_max_mm: float | None
    visible_median_mm: float | None
    status_counts: Mapping[str, int] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Mapping[str, JsonValue]) -> "IKFigures":
        """From the ``ik`` section of ``summary.json``."""
        return cls(frames=int(d["frames"]), d_mm=float(d["d_mm"]), mode=str(d["mode"]),
                   infeasible_frames=int(d["infeasible_frames"]),
                   ik_flagged_frames=int(d.get("ik_flagged_frames", 0)),
                   match_doubtful_frames=int(d.get("match_doubtful_frames", 0)),
                   filled_frames=int(d.get("filled_frames", 0)),
                   visible_within_d_fraction=_float(d.get("visible_within_d_fraction")),
                   visible_max_mm=_float(d.get("visible_max_mm")), visible_median_mm=_float(d.get("visible_median_mm")),
                   status_counts={str(k): int(v) for k, v in dict(d.get("status_counts", {})).items()})


@dataclass(frozen=True)
class TruthFigures:
    """``summary.json`` ``ground_truth``: the hidden joints against the kimono take's truth (mm)."""

    occluded_mpjpe_mm: float | None
    copy_mpjpe_mm: float | None
    ratio_to_copy: float | None
    per_joint_mm: Mapping[str, float | None] = field(default_factory=dict)
    copy_per_joint_mm: Mapping[str, float | None] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Mapping[str, JsonValue]) -> "TruthFigures":
        """From the ``ground_truth`` section of ``summary.json``."""
        copy_d = dict(d.get("copy_baseline", {}))
        return cls(occluded_mpjpe_mm=_float(d.get("occluded_mpjpe_mm")), copy_mpjpe_mm=_float(copy_d.get("occluded_mpjpe_mm")),
                   ratio_to_copy=_float(d.get("ratio_to_copy")),
                   per_joint_mm={k: _float(v) for k, v in dict(d.get("per_joint_mm", {})).items()},
                   copy_per_joint_mm={k: _float(v) for k, v in dict(copy_d.get("per_joint_mm", {})).items()})


@dataclass(frozen=True)
class CameraFigures:
    """``summary.json`` ``cameras.<name>``: STEP 4 for one camera."""

    name: str
    video_fps: float
    image_size: tuple[int, int]
    video_frames: int
    labelled_keypoints: int
    visible_keypoints: int


@dataclass(frozen=True)
class RunSummary:
    """The numbers of one run (the content of ``summary.json``; see the module docstring)."""

    name: str
    status: str
    rig: str
    fps: float
    visible_joints: tuple[str, ...]
    warnings: tuple[str, ...]
    ik: IKFigures
    cameras: tuple[CameraFigures, ...]
    ground_truth: TruthFigures | None
    document: Mapping[str, JsonValue] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_dict(cls, doc: Mapping[str, JsonValue]) -> "RunSummary":
        """The typed view of a ``summary.json`` document (keeps the document for :meth:`as_dict`)."""
        cams = tuple(CameraFigures(name=str(n), video_fps=float(c["video_fps"]), image_size=tuple(c["image_size"]),
                                   video_frames=int(c["video_frames"]), labelled_keypoints=int(c["labelled_keypoints"]),
                                   visible_keypoints=int(c["visible_keypoints"]))
                     for n, c in dict(doc.get("cameras", {})).items())
        gt = doc.get("ground_truth")
        return cls(name=str(doc["name"]), status=str(doc["status"]), rig=str(doc["rig"]), fps=float(doc["fps"]),
                   visible_joints=tuple(doc.get("visible_joints", ())),
                   warnings=tuple(doc.get("warnings", ())),
                   ik=IKFigures.from_dict(doc["ik"]),
                   cameras=cams, ground_truth=TruthFigures.from_dict(gt) if gt else None,
                   document=copy.deepcopy(dict(doc)))

    def camera(self, name: str) -> CameraFigures:
        """The figures of camera ``name`` (``KeyError`` naming the cameras there are)."""
        for c in self.cameras:
            if c.name == name:
                return c
        raise KeyError(f"no camera {name!r}; the run has: {', '.join(c.name for c in self.cameras)}")

    def as_dict(self) -> dict[str, JsonValue]:
        """The whole ``summary.json`` document (a copy)."""
        return copy.deepcopy(dict(self.document))


@dataclass(frozen=True)
class OutcomeFigures:
    """The figures of one batch row (``None``: not known, e.g. the take failed or has no truth)."""

    frames: int | None = None
    within_d: float | None = None
    infeasible: int | None = None
    mpjpe_mm: float | None = None
    copy_mm: float | None = None

    @classmethod
    def of(cls, summary: RunSummary) -> "OutcomeFigures":
        """The batch row of a run."""
        gt = summary.ground_truth
        return cls(frames=summary.ik.frames, within_d=summary.ik.visible_within_d_fraction,
                   infeasible=summary.ik.infeasible_frames, mpjpe_mm=gt.occluded_mpjpe_mm if gt else None,
                   copy_mm=gt.copy_mpjpe_mm if gt else None)

    def as_dict(self) -> dict[str, float | int]:
        """The known figures only (the JSON of ``batch --json``)."""
        return {k: v for k, v in asdict(self).items() if v is not None}
