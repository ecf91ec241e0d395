"""The IK solver seam's types: one problem, one per-frame answer, one protocol.

Every solver takes the same :class:`IKProblem` (reference pose, its joint positions and the
visible targets of ``K`` frames, and the bound ``d``) and returns one :class:`FrameSolution` per
frame; :func:`assemble` turns those into a :class:`~.result.Reconstruction`. The solvers are
chosen by name in :mod:`.solver`; adding one touches nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol, Sequence

import casadi as ca
import numpy as np

from ..errors import InputError
from .kinematics import batch_positions_mm
from .result import Reconstruction


@dataclass(frozen=True)
class FrameSolution:
    """The IK's answer for one frame.

    ``q`` ``(nq,)`` actor configuration (NaN when not solved), ``status`` a code of
    :data:`~.result.STATUS_LEGEND`, ``error_mm`` ``(|J'|,)`` distance of each visible joint to its
    target (NaN where the target is missing), ``ipopt_status`` the solver's return status(es),
    ``iterations`` solver iterations, ``seconds`` wall time, ``x`` the NLP unknowns
    (``None`` when not solved).
    """

    q: np.ndarray
    status: int
    error_mm: np.ndarray
    ipopt_status: str = ""
    iterations: int = 0
    seconds: float = 0.0
    x: np.ndarray | None = None


@dataclass(frozen=True)
class IKProblem:
    """``K`` frames to solve: ``q_ref`` ``(K, nq)`` reference configurations, ``x_ref_mm``
    ``(K, J, 3)`` their joint positions, ``targets_mm`` ``(K, |J'|, 3)`` visible targets (NaN =
    missing), ``frames`` ``(K,)`` frame numbers at ``fps``, and the bound ``d_mm``; ``filled``
    ``(K, |J'|)`` marks gap-filled targets (:mod:`wasou_ik.gap_filling`) and ``filled_sigma_mm``
    ``(K, |J'|)`` their cross-validated σ: every solver treats a filled target with a σ as a soft
    target (no bound, weight :func:`target_weights`), one without a σ (``None``) as measured
    (still marked); optionally the pose-model
    prior of :mod:`.prior_term` on the hidden joints: ``prior_mm`` ``(K, H, 3)`` means and
    ``prior_inv_s`` ``(K, H)`` inverse scales (per mm; ``None``: no prior term) and
    ``prior_shift_var`` ``(K,)`` the variance (mm²) of one offset its means may share
    (:func:`.prior_term.prior_residuals`; ``None`` or 0: none); ``floor_mm``
    ``(H,)`` the hidden joints' floor heights of :mod:`.floor` (NaN for a joint without one;
    ``None``: no floor; COBYLA, the paper's solver on the paper's objective, ignores it);
    ``start_q`` ``(K, nq)`` a start configuration per row for the per-frame solver (a re-solve
    starts each frame from its first solution, :func:`wasou_ik.steps.solve_ik`; a NaN row, or
    ``None``, the solver's own rule: the previous frame's solution)."""

    q_ref: np.ndarray
    x_ref_mm: np.ndarray
    targets_mm: np.ndarray
    frames: np.ndarray
    fps: float
    d_mm: float = 5.0
    filled: np.ndarray | None = None
    filled_sigma_mm: np.ndarray | None = None
    prior_mm: np.ndarray | None = None
    prior_inv_s: np.ndarray | None = None
    floor_mm: np.ndarray | None = None
    prior_shift_var: np.ndarray | None = None
    start_q: np.ndarray | None = None

    def start_at(self, i: int) -> np.ndarray | None:
        """``start_q`` of frame row ``i``, ``None`` where there is none (or it is not finite)."""
        if self.start_q is None:
            return None
        q = np.asarray(self.start_q[i], float)
        return q if np.isfinite(q).all() else None

    def prior_shift_at(self, i: int) -> float:
        """γ of frame row ``i`` (0 without one)."""
        return 0.0 if self.prior_shift_var is None else float(self.prior_shift_var[i])

    def has_prior_shift(self) -> bool:
        """Whether any frame's prior has a common offset (``γ > 0``: a filled head); the solver
        must then be built with ``shared_prior_shift`` (:func:`.solver.make_solver`)."""
        v = self.prior_shift_var
        return v is not None and bool(np.any(np.nan_to_num(np.asarray(v, float)) > 0))

    def __post_init__(self) -> None:
        object.__setattr__(self, "d_mm", check_d(self.d_mm))
        shape = np.shape(self.targets_mm)[:2]
        if self.filled is not None:
            f = np.asarray(self.filled, dtype=bool)
            if f.shape != shape:
                raise InputError("IK", "filled", f"mask shape {f.shape} does not match the targets' {shape}")
            object.__setattr__(self, "filled", f if f.any() else None)
        if self.filled_sigma_mm is not None:
            sg = np.asarray(self.filled_sigma_mm, dtype=float)
            if sg.shape != shape:
                raise InputError("IK", "filled_sigma_mm", f"shape {sg.shape} does not match the targets' {shape}")
            if (sg[np.isfinite(sg)] <= 0).any():
                raise InputError("IK", "filled_sigma_mm", "a filled target's σ must be positive (NaN = unknown)")
            object.__setattr__(self, "filled_sigma_mm", None if self.filled is None else sg)

    def filled_row(self, i: int) -> np.ndarray | None:
        """``(|J'|,)`` filled marks of frame ``i`` (``None`` when nothing is filled)."""
        return None if self.filled is None else self.filled[i]

    def target_weights(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """``(m, d_j)`` of frame row ``i``: each target's weight and bound (:func:`target_weights`)."""
        return target_weights(self.targets_mm.shape[1], self.d_mm, self.filled_row(i),
                              None if self.filled_sigma_mm is None else self.filled_sigma_mm[i])

    @property
    def soft(self) -> np.ndarray | None:
        """``(K, |J'|)`` bool: targets held softly (filled, with a σ), not bounded (``None``: none)."""
        if self.filled is None or self.filled_sigma_mm is None:
            return None
        return self.filled

    @property
    def n_frames(self) -> int:
        """``K``."""
        return int(len(self.q_ref))

    def subset(self, rows: Sequence[int] | np.ndarray) -> "IKProblem":
        """The problem on some rows only (e.g. COBYLA's sample of frames)."""
        rows = np.asarray(rows, dtype=np.int64)
        return replace(self, q_ref=self.q_ref[rows], x_ref_mm=self.x_ref_mm[rows], targets_mm=self.targets_mm[rows],
                       frames=np.asarray(self.frames)[rows],
                       filled=None if self.filled is None else self.filled[rows],
                       filled_sigma_mm=None if self.filled_sigma_mm is None else self.filled_sigma_mm[rows],
                       prior_mm=None if self.prior_mm is None else self.prior_mm[rows],
                       prior_inv_s=None if self.prior_inv_s is None else self.prior_inv_s[rows],
                       prior_shift_var=None if self.prior_shift_var is None else self.prior_shift_var[rows],
                       start_q=None if self.start_q is None else np.asarray(self.start_q)[rows])

    def prior_at(self, i: int) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``(μ, 1/s)`` of frame row ``i`` (``(None, None)`` without a prior)."""
        if self.prior_mm is None or self.prior_inv_s is None:
            return None, None
        return self.prior_mm[i], self.prior_inv_s[i]


def target_weights(n_visible: int, d_mm: float, filled: np.ndarray | None,
                   sigma_mm: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Per-target weight ``m_j`` and bound ``d_j`` (mm) of one frame (:mod:`.problem`), the one rule
    every solver uses for gap-filled targets.

    A measured target: ``(1, d)``. A filled one with a cross-validated σ (``sigma_mm``,
    :func:`wasou_ik.gap_filling.fill_sigma_mm`) is not a measurement but a soft target: no bound
    (``d_j = +∞``) and the residual ``‖X_j − X̂_j‖ / σ_j`` in the objective, i.e.

    .. math::

        m_j = \\min\\left(1, \\frac{σ_v}{σ_j}\\right)

    with ``σ_v`` the visible term's length scale (:data:`.posture.SIGMA_MM`): never more than a
    measured target, and 0 (no pull at all) where σ is unknown (NaN). Filled without ``sigma_mm``
    (``None``): as measured. (A scale ``τ σ_j`` like the pose-model prior's was tried, τ in
    {0.5, 1, 2, 3}: leave-one-pair-out on the five shared pairs picks τ = 1 in four folds and 2 in
    the dance fold, by 0.02 points of mean rise; so there is no scale: README, gaps section.)
    """
    from .posture import SIGMA_MM

    weight = np.ones(n_visible)
    bound = np.full(n_visible, float(d_mm))
    if filled is not None and sigma_mm is not None:
        f = np.asarray(filled, bool)
        sg = np.asarray(sigma_mm, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            m = np.where(np.isfinite(sg) & (sg > 0), np.minimum(1.0, SIGMA_MM / sg), 0.0)
        weight[f] = m[f]
        bound[f] = np.inf
    return weight, bound


def check_d(d_mm: float) -> float:
    """``d`` as float; :class:`InputError` unless ``d > 0`` and finite."""
    d = float(d_mm)
    if not (d > 0 and np.isfinite(d)):
        raise InputError("IK", "d_mm", f"the visible-joint bound must be a positive number of mm, got {d_mm!r}")
    return d


class IKSolver(Protocol):
    """What every IK solver offers (see the module docstring)."""

    name: str
    fk: ca.Function
    joints: tuple[str, ...]
    visible: tuple[str, ...]

    def solve(self, problem: IKProblem) -> list[FrameSolution]:
        """One :class:`FrameSolution` per frame of ``problem``."""
        ...  # pragma: no cover

    def reconstruct(self, problem: IKProblem) -> Reconstruction:
        """:meth:`solve` assembled into a :class:`Reconstruction`."""
        ...  # pragma: no cover


def assemble(solver: IKSolver, problem: IKProblem, solutions: Sequence[FrameSolution], nq: int) -> Reconstruction:
    """The :class:`Reconstruction` of ``solutions`` (positions by the solver's forward kinematics)."""
    k = problem.n_frames
    q = np.array([s.q for s in solutions]) if k else np.full((0, nq), np.nan)
    err = np.array([s.error_mm for s in solutions]) if k else np.full((0, len(solver.visible)), np.nan)
    return Reconstruction(joints=tuple(solver.joints), positions=batch_positions_mm(solver.fk, q),
                          frames=np.asarray(problem.frames, dtype=np.int64), fps=float(problem.fps), q=q,
                          status=np.array([s.status for s in solutions], dtype=np.int64), visible_joints=solver.visible,
                          visible_error_mm=err, d_mm=problem.d_mm, ipopt_status=tuple(s.ipopt_status for s in solutions),
                          iterations=np.array([s.iterations for s in solutions], dtype=np.int64),
                          seconds=np.array([s.seconds for s in solutions], dtype=float), mode=solver.name,
                          filled=None if problem.filled is None else problem.filled & np.isfinite(err),
                          filled_sigma_mm=None if problem.soft is None else
                          np.where(problem.filled & np.isfinite(err), problem.filled_sigma_mm, np.nan))
