"""The correspondence object that the matching stage hands to the IK stage.

Frame numbers are always the source files' own 0-based frame numbers (after any resampling the
caller did), the suit's at :attr:`Correspondence.fps` and the kimono's at
:attr:`Correspondence.kimono_fps`, never indices into a crop. The matching itself ran at
:attr:`Correspondence.match_fps` (:mod:`matching.rate`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
import math
from pathlib import Path

import numpy as np

from .diagnostics import FLAG_NAMES, flag_ranges
from .handedness import Handedness, mirror_image
from .params import MatchParams


@dataclass(frozen=True)
class Energy:
    """The MRF energy (eq. 19) of the returned labelling, by term.

    Attributes
    ----------
    data:
        Σ of the node costs (eq. 1-10).
    continuity, crossing:
        The pairwise terms between a joint's neighbouring suit frames (eq. 11, eq. 12).
    cross_joint:
        The pairwise term between joints at one suit frame (eq. 13); 0 for the ``dp`` solver.
    total:
        ``data + continuity + crossing + cross_joint``.
    gap:
        ``total`` minus the solver's lower bound (NaN when none was recorded).
    trws_decoded:
        Energy of TRW-S's own decoded labelling before ICM and the chain moves (``trws`` only).
    """

    data: float = math.nan
    continuity: float = math.nan
    crossing: float = math.nan
    cross_joint: float = math.nan
    total: float = math.nan
    gap: float = math.nan
    trws_decoded: float | None = None

    def as_dict(self) -> dict[str, float]:
        """``{"data", "continuity", "crossing", "cross_joint", "total"[, "trws_decoded"], "gap"}``: the
        layout of ``summary.json``, ``match --json`` and ``correspondence.npz``."""
        out = {"data": float(self.data), "continuity": float(self.continuity), "crossing": float(self.crossing),
               "cross_joint": float(self.cross_joint), "total": float(self.total)}
        if self.trws_decoded is not None:
            out["trws_decoded"] = float(self.trws_decoded)
        out["gap"] = float(self.gap)
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, float]) -> "Energy":
        """Read :meth:`as_dict` (missing terms NaN, as in files written before a term existed)."""
        known = {f.name for f in fields(cls)}
        return cls(**{k: (None if v is None else float(v)) for k, v in d.items() if k in known})


@dataclass(frozen=True)
class MatchRecord:
    """The settings a correspondence was made with, for the record.

    Attributes
    ----------
    params:
        The :class:`~matching.params.MatchParams` used (weights, ``k``, thresholds, rate).
    anchors:
        Known pairs ``(joint, suit frame, kimono frame)``, each take's own frame numbers.
    reference:
        The joint the disagree flag judged the posture from (``None``: the frame's mean joint).
    """

    params: MatchParams = field(default_factory=MatchParams)
    anchors: tuple[tuple[str, int, int], ...] = ()
    reference: str | None = None

    def as_dict(self) -> dict[str, object]:
        """Every :class:`MatchParams` field, then ``anchors`` (``[[joint, suit, kimono], ...]``) and
        ``reference``: the ``params`` layout of ``correspondence.npz``."""
        return {**self.params.as_dict(), "anchors": [[str(j), int(a), int(b)] for j, a, b in self.anchors],
                "reference": self.reference}

    @classmethod
    def from_dict(cls, d: Mapping[str, object]) -> "MatchRecord":
        """Read :meth:`as_dict` (a field missing from an older file takes its default)."""
        known = {f.name for f in fields(MatchParams)}
        params = MatchParams(**{k: v for k, v in d.items() if k in known})
        anchors = tuple((str(j), int(a), int(b)) for j, a, b in d.get("anchors", ()))  # type: ignore[union-attr]
        ref = d.get("reference")
        return cls(params=params, anchors=anchors, reference=None if ref is None else str(ref))


#: Share of flagged frames above which a summary line says that the time map is doubtful almost everywhere.
MOSTLY_FLAGGED = 0.5


@dataclass(frozen=True)
class FlagSummary:
    """The doubt flags of a correspondence (:mod:`matching.diagnostics`) in plain numbers.

    Attributes
    ----------
    count:
        Flagged kimono frames.
    frames:
        Kimono frames in all.
    ranges:
        ``[start, stop)`` runs of flagged frames, in kimono frame numbers.
    by_kind:
        Frames carrying each kind of flag (a frame may carry several), by the names of
        :data:`~matching.diagnostics.FLAG_NAMES`.
    """

    count: int
    frames: int
    ranges: tuple[tuple[int, int], ...]
    by_kind: Mapping[str, int]

    @property
    def fraction(self) -> float:
        """Share of the kimono frames that are flagged (0 for an empty take)."""
        return self.count / self.frames if self.frames else 0.0

    def as_dict(self) -> dict[str, object]:
        """``{"count", "ranges", "by_kind"}`` (plain JSON types; the layout of ``match --json``,
        ``summary.json`` and ``evaluate --json``)."""
        return {"count": int(self.count), "ranges": [[int(a), int(b)] for a, b in self.ranges],
                "by_kind": {k: int(v) for k, v in self.by_kind.items()}}

    def line(self) -> str:
        """``flagged N frames (a:b ...)``, and a plain warning when most frames are flagged."""
        ranges = " ".join(f"{a}:{b}" for a, b in self.ranges[:4]) + (" ..." if len(self.ranges) > 4 else "")
        out = f"flagged {self.count} frames" + (f" ({ranges})" if self.count else "")
        w = self.warning()
        return out + (f"; {w}" if w else "")

    def warning(self) -> str | None:
        """A plain warning when more than :data:`MOSTLY_FLAGGED` of the frames are flagged (the
        ranges then tell a user little), else ``None``."""
        if self.fraction <= MOSTLY_FLAGGED:
            return None
        kinds = ", ".join(f"{k} {v}" for k, v in self.by_kind.items() if v)
        return (f"the time map is doubtful on {100 * self.fraction:.0f} % of the kimono frames ({kinds}): "
                "the two takes may not repeat one act in one order; the matched suit pose is a weak prior there")

@dataclass(frozen=True)
class Correspondence:
    """Which moment of the suit take each moment of the kimono take is, and how sure the match is.

    Attributes
    ----------
    joints:
        The visible joints the MRF used (one node row per joint).
    suit_frames:
        ``(Nm,)`` int, the suit frame number of each node column.
    kimono_frames:
        ``(Nc,)`` int, the kimono frame numbers covered by the dense map.
    labels:
        ``(J, Nm)`` int, kimono frame number that node (joint j, suit frame n_m) maps to;
        ``-1`` where a node has no label.
    kimono_to_suit:
        ``(Nc,)`` float, monotone non-decreasing fractional suit frame number for every kimono
        frame in ``kimono_frames`` (the dense resampled map).
    suit_to_kimono:
        ``(Nm,)`` float, its inverse: fractional kimono frame for every suit frame.
    fps:
        The suit take's rate (frames per second) of ``suit_frames`` and ``kimono_to_suit``.
    kimono_fps:
        The kimono take's rate of ``kimono_frames``, ``labels`` and ``suit_to_kimono``
        (``None``: same as ``fps``).
    match_fps:
        The rate the matching ran at (``None``: ``fps``).
    offset_mm, yaw_deg:
        The rigid alignment in the floor plane, ``kimono ≈ R_up(yaw_deg) suit + offset_mm``
        (:mod:`matching.alignment`; zeros when global alignment was off).
    up_axis:
        The vertical axis the turn is about.
    confidence:
        ``(Nc,)`` per kimono frame, in ``(-∞, 1]``: ``1 - D(c, s(c)) / D_else(c)`` with ``D`` the
        pose distance of the kimono frame to the matched suit moment and ``D_else`` its best
        distance to any suit moment more than 0.5 s away (:mod:`matching.diagnostics`).
        ``None`` for results saved before it existed.
    flags:
        ``(Nc,)`` uint8 bit set per kimono frame (:data:`matching.diagnostics.FLAGS`): plateau,
        jump, low confidence. A flagged frame's reference is doubtful.
    handedness:
        :class:`matching.handedness.Handedness`: whether the kimono take was found to be the suit
        take's mirror image (then the suit frames, labels and alignment refer to that mirror image,
        :meth:`suit_as_matched`), and how sure the test was. Not tested for results saved before it.
    notes:
        One line per way the diagnostics are weaker than usual (``()``: none; e.g. the posture
        map's unconstrained fallback behind the disagree flag); the pipeline's summary, ``evaluate
        --json`` and the report carry them as warnings.
    energy:
        :class:`Energy` of the returned labelling by term (``data``, ``continuity``, ``crossing``,
        ``cross_joint``), ``total`` and ``gap`` to the lower bound.
    lower_bound:
        TRW-S lower bound on the energy (``-inf`` when the solver gives none).
    crossings:
        Number of (joint, n_m) with ``labels[j, n_m + 1] < labels[j, n_m]``.
    iterations:
        Solver iterations (TRW-S sweeps + ICM sweeps + chain rounds, or 1 for dp).
    seconds:
        Wall time of the match.
    solver:
        ``"trws"`` or ``"dp"`` (or another registered solver name).
    params:
        :class:`MatchRecord`: the settings used (weights, k, thresholds, anchors, reference).
    """

    joints: tuple[str, ...]
    suit_frames: np.ndarray
    kimono_frames: np.ndarray
    labels: np.ndarray
    kimono_to_suit: np.ndarray
    suit_to_kimono: np.ndarray
    fps: float
    offset_mm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    energy: Energy = field(default_factory=Energy)
    lower_bound: float = float("-inf")
    crossings: int = 0
    iterations: int = 0
    seconds: float = 0.0
    solver: str = ""
    params: MatchRecord = field(default_factory=MatchRecord)
    kimono_fps: float | None = None
    match_fps: float | None = None
    yaw_deg: float = 0.0
    up_axis: str = "z"
    confidence: np.ndarray | None = None
    flags: np.ndarray | None = None
    notes: tuple[str, ...] = ()
    handedness: Handedness = field(default_factory=Handedness.not_tested)

    def __post_init__(self) -> None:
        if self.kimono_fps is None:
            object.__setattr__(self, "kimono_fps", float(self.fps))
        if self.match_fps is None:
            object.__setattr__(self, "match_fps", float(self.fps))
        if self.flags is None:
            object.__setattr__(self, "flags", np.zeros(len(self.kimono_frames), np.uint8))

    def suit_time(self, kimono_frame: int | np.ndarray) -> np.ndarray:
        """Fractional suit frame for kimono frame number(s), by the dense map (clamped at the ends)."""
        return np.interp(np.asarray(kimono_frame, dtype=float), self.kimono_frames.astype(float),
                         self.kimono_to_suit)

    def flagged(self, kimono_frame: int | np.ndarray, kinds: int = 0xFF) -> np.ndarray:
        """Whether the map at kimono frame number(s) is doubtful (nearest kimono frame; a flag of the
        bit mask ``kinds``, e.g. :data:`~matching.diagnostics.JUMP`; default any flag)."""
        i = np.clip(np.rint(np.asarray(kimono_frame, float) - self.kimono_frames[0]), 0, len(self.kimono_frames) - 1)
        return (np.asarray(self.flags)[i.astype(np.int64)] & kinds) != 0

    def flag_summary(self) -> FlagSummary:
        """The flagged kimono frames, their ``[start, stop)`` ranges in kimono frame numbers, and
        the count of each kind (:data:`~matching.diagnostics.FLAG_NAMES`)."""
        f = np.asarray(self.flags)
        k0 = int(self.kimono_frames[0]) if len(self.kimono_frames) else 0
        return FlagSummary(count=int(np.count_nonzero(f)), frames=len(self.kimono_frames),
                           ranges=tuple((a + k0, b + k0) for a, b in flag_ranges(f != 0)),
                           by_kind={name: int(np.count_nonzero(f & bit)) for bit, name in FLAG_NAMES.items()})

    @property
    def mirrored(self) -> bool:
        """The kimono take was matched against the suit take's mirror image (:mod:`matching.handedness`)."""
        return bool(self.handedness.mirrored)

    def suit_as_matched(self, suit_points: np.ndarray, pairs: Sequence[tuple[int, int]]) -> np.ndarray:
        """The suit take's ``(N, J, 3)`` points as the matching saw them: unchanged, or their mirror image
        (:func:`matching.handedness.mirror_image` about :attr:`up_axis`, the ``(left, right)`` column
        ``pairs`` of these points exchanged) when the correspondence is :attr:`mirrored`. The suit
        frames, the labels and the alignment (:meth:`to_kimono_space`) refer to these points."""
        if not self.mirrored:
            return np.asarray(suit_points, float)
        return mirror_image(suit_points, pairs, "xyz".index(self.up_axis))

    def to_suit_space(self, kimono_points: np.ndarray) -> np.ndarray:
        """Kimono-frame points ``(..., 3)`` mm in the suit's frame: ``R^T (x - offset)``."""
        from .alignment import Rigid

        return Rigid(float(self.yaw_deg), np.asarray(self.offset_mm, float), "xyz".index(self.up_axis)).to_suit(kimono_points)

    def to_kimono_space(self, suit_points: np.ndarray) -> np.ndarray:
        """Suit-frame points ``(..., 3)`` mm in the kimono's frame: ``R x + offset``."""
        from .alignment import Rigid

        return Rigid(float(self.yaw_deg), np.asarray(self.offset_mm, float), "xyz".index(self.up_axis)).to_kimono(suit_points)

    def summary(self) -> dict[str, object]:
        """The figures of the match for a summary file (plain JSON types): solver, energy by term,
        bound, crossings, iterations, the matching rate, the alignment, the flags and the
        median confidence; ``notes``, the ways the diagnostics were weaker."""
        conf = None if self.confidence is None else np.asarray(self.confidence, float)
        return {
            "solver": self.solver, "energy": self.energy.as_dict(), "lower_bound": float(self.lower_bound),
            "crossings": int(self.crossings), "iterations": int(self.iterations), "match_fps": float(self.match_fps),
            "yaw_deg": float(self.yaw_deg), "offset_mm": np.asarray(self.offset_mm, float).tolist(),
            "flags": self.flag_summary().as_dict(),
            "confidence_median": float(np.nanmedian(conf)) if conf is not None and np.isfinite(conf).any() else None,
            "notes": list(self.notes),
            "handedness": self.handedness.as_dict(),
        }

    def summary_line(self) -> str:
        """One line for a human: frames, energy, yaw, offset, flags (and the notes)."""
        off = ", ".join(f"{v:.0f}" for v in np.asarray(self.offset_mm, float))
        return (f"matched {len(self.kimono_frames)} kimono frames to {len(self.suit_frames)} suit frames "
                f"at {self.match_fps:g} fps: energy {self.energy.total:.0f}, "
                f"crossings {self.crossings}, yaw {self.yaw_deg:.1f} deg, offset ({off}) mm, "
                + ("mirror image of the suit take, " if self.mirrored else "")
                + self.flag_summary().line() + "".join(f"; {n}" for n in self.notes))

    def save(self, path: str | Path) -> None:
        """Write as ``.npz`` (arrays as arrays, dicts as JSON strings)."""
        import json

        conf = np.full(len(self.kimono_frames), np.nan) if self.confidence is None else np.asarray(self.confidence, float)
        np.savez(
            path,
            joints=np.array(self.joints), suit_frames=self.suit_frames, kimono_frames=self.kimono_frames,
            labels=self.labels, kimono_to_suit=self.kimono_to_suit, suit_to_kimono=self.suit_to_kimono,
            fps=np.float64(self.fps), kimono_fps=np.float64(self.kimono_fps), match_fps=np.float64(self.match_fps),
            offset_mm=np.asarray(self.offset_mm, dtype=float), yaw_deg=np.float64(self.yaw_deg),
            up_axis=self.up_axis, confidence=conf, flags=np.asarray(self.flags, np.uint8),
            energy=json.dumps(self.energy.as_dict()), lower_bound=np.float64(self.lower_bound),
            crossings=np.int64(self.crossings), iterations=np.int64(self.iterations),
            seconds=np.float64(self.seconds), solver=self.solver, params=json.dumps(self.params.as_dict(), default=str),
            notes=json.dumps(list(self.notes)), handedness=json.dumps(self.handedness.as_dict()),
        )

    @classmethod
    def load(cls, path: str | Path) -> "Correspondence":
        """Read what :meth:`save` wrote (files from before the diagnostics load with no turn and no flags)."""
        import json

        with np.load(path, allow_pickle=False) as z:
            has = set(z.files)
            fps = float(z["fps"])
            return cls(
                joints=tuple(str(j) for j in z["joints"]), suit_frames=z["suit_frames"],
                kimono_frames=z["kimono_frames"], labels=z["labels"], kimono_to_suit=z["kimono_to_suit"],
                suit_to_kimono=z["suit_to_kimono"], fps=fps, offset_mm=z["offset_mm"],
                energy=Energy.from_dict(json.loads(str(z["energy"]))), lower_bound=float(z["lower_bound"]),
                crossings=int(z["crossings"]), iterations=int(z["iterations"]), seconds=float(z["seconds"]),
                solver=str(z["solver"]), params=MatchRecord.from_dict(json.loads(str(z["params"]))),
                kimono_fps=float(z["kimono_fps"]) if "kimono_fps" in has else fps,
                match_fps=float(z["match_fps"]) if "match_fps" in has else fps,
                yaw_deg=float(z["yaw_deg"]) if "yaw_deg" in has else 0.0,
                up_axis=str(z["up_axis"]) if "up_axis" in has else "z",
                confidence=z["confidence"] if "confidence" in has else None,
                flags=z["flags"] if "flags" in has else None,
                notes=tuple(json.loads(str(z["notes"]))) if "notes" in has else (),
                handedness=Handedness.from_dict(json.loads(str(z["handedness"]))) if "handedness" in has
                else Handedness.not_tested(),
            )
