"""The correspondence object that the matching stage hands to the IK stage.

Frame numbers are always the source files' own 0-based frame numbers (after any resampling the
pipeline did, at the rate :attr:`Correspondence.fps`), never indices into a crop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Correspondence:
    """Which moment of the suit take each moment of the kimono take is.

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
        The rate both takes were matched at (frames per second).
    offset_mm:
        ``(3,)`` rigid translation such that ``kimono ≈ suit + offset_mm`` (zeros when global
        alignment was off).
    energy:
        Energy of the returned labelling split by term (``data``, ``continuity``, ``crossing``,
        ``cross_joint``) plus ``total``.
    lower_bound:
        TRW-S lower bound on the energy (``-inf`` when the solver gives none).
    crossings:
        Number of (joint, n_m) with ``labels[j, n_m + 1] < labels[j, n_m]``.
    iterations:
        Solver iterations (TRW-S sweeps + ICM sweeps, or 1 for dp).
    seconds:
        Wall time of the match.
    solver:
        ``"trws"`` or ``"dp"`` (or another registered solver name).
    params:
        The settings used (weights, k, thresholds, anchors) for the record.
    """

    joints: tuple[str, ...]
    suit_frames: np.ndarray
    kimono_frames: np.ndarray
    labels: np.ndarray
    kimono_to_suit: np.ndarray
    suit_to_kimono: np.ndarray
    fps: float
    offset_mm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    energy: dict = field(default_factory=dict)
    lower_bound: float = float("-inf")
    crossings: int = 0
    iterations: int = 0
    seconds: float = 0.0
    solver: str = ""
    params: dict = field(default_factory=dict)

    def suit_time(self, kimono_frame: int | np.ndarray) -> np.ndarray:
        """Fractional suit frame for kimono frame number(s), by the dense map (clamped at the ends)."""
        return np.interp(np.asarray(kimono_frame, dtype=float), self.kimono_frames.astype(float),
                         self.kimono_to_suit)

    def save(self, path: str | Path) -> None:
        """Write as ``.npz`` (arrays as arrays, dicts as JSON strings)."""
        import json

        np.savez(
            path,
            joints=np.array(self.joints), suit_frames=self.suit_frames, kimono_frames=self.kimono_frames,
            labels=self.labels, kimono_to_suit=self.kimono_to_suit, suit_to_kimono=self.suit_to_kimono,
            fps=np.float64(self.fps), offset_mm=np.asarray(self.offset_mm, dtype=float),
            energy=json.dumps(self.energy), lower_bound=np.float64(self.lower_bound),
            crossings=np.int64(self.crossings), iterations=np.int64(self.iterations),
            seconds=np.float64(self.seconds), solver=self.solver, params=json.dumps(self.params, default=str),
        )

    @classmethod
    def load(cls, path: str | Path) -> "Correspondence":
        """Read what :meth:`save` wrote."""
        import json

        with np.load(path, allow_pickle=False) as z:
            return cls(
                joints=tuple(str(j) for j in z["joints"]), suit_frames=z["suit_frames"],
                kimono_frames=z["kimono_frames"], labels=z["labels"], kimono_to_suit=z["kimono_to_suit"],
                suit_to_kimono=z["suit_to_kimono"], fps=float(z["fps"]), offset_mm=z["offset_mm"],
                energy=json.loads(str(z["energy"])), lower_bound=float(z["lower_bound"]),
                crossings=int(z["crossings"]), iterations=int(z["iterations"]), seconds=float(z["seconds"]),
                solver=str(z["solver"]), params=json.loads(str(z["params"])),
            )
