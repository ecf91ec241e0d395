"""Settings of the MRF matching (weights of eq. 1-14, candidate count, solver limits).

Two presets:

* :meth:`MatchParams.paper` is §8.2.1 exactly: ``w_d 1, w_f 15, w_v 3, w_χ 500, w_c1 600,
  w_c2 200, w_o 300, k 200``, at most 10 TRW-S iterations, raw frame numbers in eq. 1 and
  eq. 11, no global alignment. Its time term ``w_f |n_m - n_c|`` (eq. 1) and continuity term
  ``|(n_c - n_m) - (n'_c - (n_m + 1))|`` (eq. 11) both pull towards ``n_c - n_m = const``, i.e.
  equal speed, and §9 reports failure when the two performances differ in speed.
* :meth:`MatchParams.default` keeps every weight of the paper but replaces the raw frame numbers
  by a first-pass time map ``τ(n_m)`` (``time_map="dp"``): eq. 1 becomes
  ``w_d Σ|m_k - c_k| + w_f |τ(n_m) - n_c|`` and eq. 11 becomes
  ``|(n'_c - n_c) - (τ(n_m + 1) - τ(n_m))|``, so the terms pull towards the estimated speed ratio
  instead of 1. ``τ`` comes from the exact shared-warp dynamic programme (:mod:`matching.dp`) run
  with ``w_f = 0`` and the first-pass continuity weights ``first_pass_w_c1`` /
  ``first_pass_w_c2`` (a DTW-like monotone warp), then smoothed. It also estimates the global
  rigid offset (:mod:`matching.alignment`). This preset passes the ±20 % time-warp test.

Positions are millimetres and frames integers at the matching rate :attr:`MatchParams.rate`
(59.94 fps, the paper's rate; :mod:`matching.rate`); the weights are the paper's numbers in those
units.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
import math

from .errors import MatchingInputError
from .rate import PAPER_RATE

_WEIGHTS = ("w_d", "w_f", "w_v", "w_chi", "w_c1", "w_c2", "w_o")
#: Values of :attr:`MatchParams.mirror`.
MIRROR_SETTINGS = ("test", "mirrored", "recorded", "off")


@dataclass(frozen=True)
class MatchParams:
    """Weights and limits of the matching MRF (see the module docstring for the two presets).

    Attributes
    ----------
    w_d, w_f:
        Eq. 1: weight of the L1 position distance (per mm) and of the frame distance (per frame).
    w_v, w_chi:
        Eq. 10: weights of the speed difference ``d_v = |‖v_m‖ - ‖v_c‖|`` (mm/frame) and of the
        curvature difference ``d_χ = |χ_m - χ_c|`` (eq. 9, 1/mm).
    w_c1, w_c2:
        Eq. 11 continuity and eq. 12 crossing penalty (``w_penalty``) along time within a joint.
    w_o:
        Eq. 13: cross-joint term between nodes of the same suit frame.
    k:
        Candidates per node, the nearest kimono samples of the same joint under eq. 1. The paper
        uses 200; the default preset 64, since its first-pass time map already localises the
        labels (the true label lies within a frame or two of ``τ``): on the benchmark's paper-size
        case and its 10,000-frame case k = 64 and k = 200 reach the same energy, while k = 200
        on 10,000 frames needs about 36 s and 2.1 GB against 15 s and 0.75 GB
        (``scripts/bench_matching.py``).
    max_distance:
        Candidates with ``d_m`` (eq. 1) above this are dropped (the paper's unstated threshold);
        ``inf`` keeps all ``k``. The nearest candidate is always kept.
    iterations:
        Maximum TRW-S iterations (the paper: 10); ICM then runs until no node changes.
    tolerance:
        TRW-S stops early when the lower bound improves by less than this (relative) between two
        evaluations of the bound.
    bound_every:
        Evaluate the TRW-S bound every this many sweeps (each costs about one sweep); ``0``: only
        after the last sweep (no early stop).
    time_map:
        ``"none"``: raw frame numbers in eq. 1 / eq. 11 (the paper). ``"dp"``: a first-pass time
        map from the shared-warp dynamic programme replaces them.
    first_pass_w_c1, first_pass_w_c2:
        Continuity and crossing weights of the first pass (``w_f = 0`` there).
    first_pass_k:
        Candidates per node in the first pass (its chain's labels are the union over joints).
    smooth_frames:
        Width (frames) of the moving average applied to the first-pass map.
    global_alignment:
        Estimate and remove a rigid offset ``kimono ≈ suit + offset`` (not in the paper).
    realign_mm:
        The first-pass time map is recomputed after the refined rigid fit only when that fit
        moves the suit's points by more than this (median, mm).
    rate:
        The matching rate (fps) at which the weights are defined; both takes are resampled to it
        (:mod:`matching.rate`). The paper's 59.94 fps.
    mirror:
        Which side the kimono take performs the act to (not in the paper; :mod:`matching.handedness`;
        needs the left/right pairs, ``mirror_pairs`` of :func:`matching.match`): ``"test"`` finds out
        (the kimono take is matched against the suit take's mirror image when the test says it is
        one), ``"mirrored"`` and ``"recorded"`` set it (the test still runs and is reported beside
        the setting: for a take whose side the studio knows and the test cannot tell), ``"off"``
        runs no test and matches as recorded.
    """

    w_d: float = 1.0
    w_f: float = 15.0
    w_v: float = 3.0
    w_chi: float = 500.0
    w_c1: float = 600.0
    w_c2: float = 200.0
    w_o: float = 300.0
    k: int = 64
    max_distance: float = math.inf
    iterations: int = 10
    tolerance: float = 1e-6
    bound_every: int = 0
    time_map: str = "dp"
    first_pass_w_c1: float = 20.0
    first_pass_w_c2: float = 2000.0
    first_pass_k: int = 60
    smooth_frames: int = 9
    global_alignment: bool = True
    realign_mm: float = 10.0
    rate: float = PAPER_RATE
    mirror: str = "test"

    @classmethod
    def paper(cls) -> "MatchParams":
        """§8.2.1 exactly: raw frame numbers, k = 200, no alignment, no mirror test, 10 TRW-S iterations."""
        return cls(k=200, time_map="none", global_alignment=False, mirror="off")

    @classmethod
    def default(cls) -> "MatchParams":
        """The paper's weights with a first-pass time map and global alignment (passes the warp test)."""
        return cls()

    @classmethod
    def preset(cls, name: str) -> "MatchParams":
        """``"default"`` or ``"paper"``."""
        if name == "paper":
            return cls.paper()
        if name == "default":
            return cls.default()
        raise MatchingInputError("params", "preset", f"unknown preset {name!r}; use 'default' or 'paper'")

    def with_(self, **changes: object) -> "MatchParams":
        """A copy with some fields changed (validated); ``None`` values keep the current value."""
        unknown = sorted(set(changes) - set(self.__dataclass_fields__))
        if unknown:
            raise MatchingInputError("params", unknown[0], "unknown matching parameter")
        out = replace(self, **{k: v for k, v in changes.items() if v is not None})
        out.validate()
        return out

    def validate(self) -> None:
        """Raise :class:`MatchingInputError` for negative weights, ``k < 1`` and the like."""
        for name in _WEIGHTS + ("first_pass_w_c1", "first_pass_w_c2"):
            value = float(getattr(self, name))
            if not (value >= 0.0) or not math.isfinite(value):
                raise MatchingInputError("params", name, f"weight must be a finite number >= 0, got {value!r}")
        for name in ("k", "first_pass_k"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise MatchingInputError("params", name, f"need at least 1 candidate per node, got {v!r}")
        if int(self.iterations) != self.iterations or self.iterations < 0:
            raise MatchingInputError("params", "iterations", f"must be an integer >= 0, got {self.iterations!r}")
        if not (self.max_distance > 0):
            raise MatchingInputError("params", "max_distance", f"must be > 0, got {self.max_distance!r}")
        if self.mirror not in MIRROR_SETTINGS:
            raise MatchingInputError("params", "mirror", f"must be one of {', '.join(MIRROR_SETTINGS)}, got {self.mirror!r}")
        if self.time_map not in ("none", "dp"):
            raise MatchingInputError("params", "time_map", f"must be 'none' or 'dp', got {self.time_map!r}")
        if not (self.rate > 0 and math.isfinite(self.rate)):
            raise MatchingInputError("params", "rate", f"must be a positive frame rate, got {self.rate!r}")
        if int(self.smooth_frames) != self.smooth_frames or self.smooth_frames < 1:
            raise MatchingInputError("params", "smooth_frames", f"must be an integer >= 1, got {self.smooth_frames!r}")

    def as_dict(self) -> dict[str, object]:
        """Every field by name (plain types), for the result record."""
        return asdict(self)
