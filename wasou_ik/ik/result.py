"""The result of the IK stage: every rig joint for every kimono frame.

Status codes (one per frame, :data:`STATUS_LEGEND`):

====  ==================  ==================================================================
code  name                meaning
====  ==================  ==================================================================
0     ``ok``              solved, every present visible joint within ``d`` of its target
1     ``partial``         solved and within ``d``, but some visible joints were missing
2     ``infeasible``      the hard bound could not be met; re-solved without it (flagged)
3     ``no_targets``      every visible joint missing: not solved, positions NaN
4     ``solver_failed``   IPOPT failed even without the bound; positions are its last iterate
5     ``filled``          solved and within the bounds, every visible joint present, but some
                          of them gap-filled (:mod:`wasou_ik.gap_filling`; soft targets, no bound)
6     ``doubtful_ref``    solved and within the bounds, but the matching flagged this frame's time
                          map (plateau, jump or low confidence, :mod:`matching.diagnostics`):
                          the suit pose it started from may be the wrong moment
====  ==================  ==================================================================

A frame with missing *and* filled targets is ``partial``; :attr:`Reconstruction.filled` marks
every filled target sample whatever the frame's status.

Two separate counts, each with one definition here: :attr:`Reconstruction.ik_flagged`, the frames the
IK itself flags (some visible target missing, the bound not met, not solved), and
:attr:`Reconstruction.match_doubtful`, the frames solved within the bounds whose reference the
matching flagged (``doubtful_ref``). A ``partial`` frame with a doubtful reference is both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

OK, PARTIAL, INFEASIBLE, NO_TARGETS, SOLVER_FAILED, FILLED, DOUBTFUL_REFERENCE = 0, 1, 2, 3, 4, 5, 6

#: Slack (mm) on the bound ``d`` when checking a point: IPOPT's constraint tolerance.
BOUND_TOL_MM = 1e-3


def within_d(error_mm: np.ndarray, d_mm: float | np.ndarray) -> np.ndarray:
    """The one "within d" test: ``(..., |J'|)`` distances → ``(...)`` bool, True where every
    present (finite) visible joint is within ``d_mm +`` :data:`BOUND_TOL_MM` and at least one is
    present (``d_mm`` a number, or one bound per target broadcast against ``error_mm``)."""
    err = np.asarray(error_mm, float)
    present = np.isfinite(err)
    return np.where(present, err <= d_mm + BOUND_TOL_MM, True).all(axis=-1) & present.any(axis=-1)

#: Frame status code -> name.
STATUS_LEGEND: dict[int, str] = {
    OK: "ok",
    PARTIAL: "partial",
    INFEASIBLE: "infeasible",
    NO_TARGETS: "no_targets",
    SOLVER_FAILED: "solver_failed",
    FILLED: "filled",
    DOUBTFUL_REFERENCE: "doubtful_ref",
}


@dataclass(frozen=True)
class Reconstruction:
    """All rig joints of every kimono frame.

    Attributes
    ----------
    joints:
        Rig joint names (columns of ``positions``).
    positions:
        ``(F, J, 3)`` millimetres; NaN in frames with status ``no_targets``.
    frames:
        ``(F,)`` kimono frame numbers (the source file's numbering at ``fps``).
    fps:
        Frame rate of ``frames``.
    q:
        ``(F, nq)`` actor configuration per frame (Pinocchio convention: metres, quaternion
        x, y, z, w, radians); NaN rows where not solved.
    status:
        ``(F,)`` int codes, see :data:`STATUS_LEGEND`.
    visible_joints:
        The visible joints J' (columns of ``visible_error_mm``).
    visible_error_mm:
        ``(F, |J'|)`` distance ``‖X_j − X_j^c‖`` in mm; NaN where the target was missing.
    d_mm:
        The bound the frames were solved with.
    ipopt_status:
        IPOPT's ``return_status`` string per frame (``""`` where not solved).
    iterations:
        ``(F,)`` IPOPT iterations per frame (summed over a re-solve).
    seconds:
        ``(F,)`` wall time of the solve(s) of each frame (per-frame mode; in trajectory mode
        the window time divided by its frames).
    mode:
        ``"frame"`` or ``"trajectory"``.
    filled:
        ``(F, |J'|)`` bool: the target was gap-filled, not measured (``None``: none was).
    filled_sigma_mm:
        ``(F, |J'|)`` the cross-validated σ (mm) of each filled target, which the IK held as a soft
        target without a bound (:func:`.solution.target_weights`); NaN elsewhere; ``None``: the
        filled targets (if any) were held like measured ones.
    sigma_mm:
        ``(F, J)`` uncertainty of every joint in mm (:mod:`.prior_term`: the fused σ of the
        pose model and the matched pose for hidden joints, 0 for measured visible joints, NaN
        where unknown), or ``None`` when the IK ran without the pose model.
    """

    joints: tuple[str, ...]
    positions: np.ndarray
    frames: np.ndarray
    fps: float
    q: np.ndarray
    status: np.ndarray
    visible_joints: tuple[str, ...]
    visible_error_mm: np.ndarray
    d_mm: float
    ipopt_status: tuple[str, ...] = ()
    iterations: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    seconds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mode: str = "frame"
    sigma_mm: np.ndarray | None = None
    filled: np.ndarray | None = None
    filled_sigma_mm: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        """Number of frames ``F``."""
        return int(self.positions.shape[0])

    def with_rows(self, rows: np.ndarray, again: "Reconstruction") -> "Reconstruction":
        """This reconstruction with the frames ``rows`` (indices, in order) taken from ``again``, a
        re-solve of those frames alone (``again.n_frames == len(rows)``): positions, ``q``, status,
        errors, IPOPT status, σ and fill marks from the re-solve; ``iterations`` and ``seconds``
        summed over both solves of each re-solved frame."""
        from dataclasses import replace

        rows = np.asarray(rows, dtype=np.int64)
        if again.n_frames != len(rows) or not np.array_equal(again.frames, np.asarray(self.frames)[rows]):
            raise ValueError(f"a re-solve of {len(rows)} frames must hold exactly those frames")

        def put(a, b):
            if a is None or b is None:
                return a if b is None else b
            out = np.array(a)
            out[rows] = b
            return out

        status = list(self.ipopt_status) if self.ipopt_status else [""] * self.n_frames
        for i, r in enumerate(rows):
            status[r] = again.ipopt_status[i] if again.ipopt_status else ""
        iters, secs = np.array(self.iterations), np.array(self.seconds, float)
        if len(iters) == self.n_frames and len(again.iterations) == len(rows):
            iters[rows] += again.iterations
        if len(secs) == self.n_frames and len(again.seconds) == len(rows):
            secs[rows] += again.seconds
        return replace(self, positions=put(self.positions, again.positions), q=put(self.q, again.q),
                       status=put(self.status, again.status),
                       visible_error_mm=put(self.visible_error_mm, again.visible_error_mm),
                       ipopt_status=tuple(status), iterations=iters, seconds=secs,
                       sigma_mm=put(self.sigma_mm, again.sigma_mm), filled=put(self.filled, again.filled),
                       filled_sigma_mm=put(self.filled_sigma_mm, again.filled_sigma_mm))

    @property
    def flagged(self) -> np.ndarray:
        """``(F,)`` bool: frames whose status is not ``ok`` (IK flags, gap-filled and doubtful references alike)."""
        return self.status != OK

    @property
    def ik_flagged(self) -> np.ndarray:
        """``(F,)`` bool: frames the IK flags: ``partial`` (some visible target missing, also when the
        status became ``doubtful_ref``), ``infeasible``, ``no_targets`` or ``solver_failed``."""
        err = np.asarray(self.visible_error_mm, float)
        present = np.isfinite(err)
        partial = present.any(axis=1) & ~present.all(axis=1) if err.ndim == 2 else np.zeros(self.n_frames, bool)
        return np.isin(self.status, (PARTIAL, INFEASIBLE, NO_TARGETS, SOLVER_FAILED)) | (
            partial & (self.status == DOUBTFUL_REFERENCE))

    @property
    def match_doubtful(self) -> np.ndarray:
        """``(F,)`` bool: frames solved within the bounds whose time map the matching flagged (``doubtful_ref``)."""
        return self.status == DOUBTFUL_REFERENCE

    def count(self, code: int) -> int:
        """Number of frames with status ``code``."""
        return int(np.sum(self.status == code))

    def status_names(self) -> list[str]:
        """Status name of every frame."""
        return [STATUS_LEGEND[int(s)] for s in self.status]

    @property
    def bound_mm(self) -> np.ndarray:
        """``(F, |J'|)`` the bound each target was held to: ``d_mm``, ``+∞`` for a soft (filled, with a σ) one."""
        d = np.full(np.shape(self.visible_error_mm), float(self.d_mm))
        if self.filled is not None and self.filled_sigma_mm is not None:
            d[np.asarray(self.filled, bool)] = np.inf
        return d

    @property
    def filled_frames(self) -> np.ndarray:
        """``(F,)`` bool: some target of the frame was gap-filled."""
        if self.filled is None:
            return np.zeros(self.n_frames, dtype=bool)
        return np.asarray(self.filled, bool).any(axis=1)

    def within_bound(self) -> np.ndarray:
        """``(F,)`` bool: :func:`within_d` of every frame against each target's bound
        (:attr:`bound_mm`; False when no visible joint is present)."""
        return within_d(self.visible_error_mm, self.bound_mm)
