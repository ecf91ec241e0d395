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
    ``(K, |J'|)`` marks gap-filled targets (:mod:`wasou_ik.gap_filling`), held within ``d_filled_mm``
    (default ``d_mm``) and weighted ``(d_mm / d_filled_mm)²`` (:mod:`.problem`; the per-frame
    solver; the others treat them as measured and still mark them); optionally the pose-model
    prior of :mod:`.prior_term` on the hidden joints: ``prior_mm`` ``(K, H, 3)`` means and
    ``prior_inv_s`` ``(K, H)`` inverse scales (per mm; ``None``: no prior term)."""

    q_ref: np.ndarray
    x_ref_mm: np.ndarray
    targets_mm: np.ndarray
    frames: np.ndarray
    fps: float
    d_mm: float = 5.0
    filled: np.ndarray | None = None
    d_filled_mm: float | None = None
    prior_mm: np.ndarray | None = None
    prior_inv_s: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "d_mm", check_d(self.d_mm))
        if self.d_filled_mm is not None:
            object.__setattr__(self, "d_filled_mm", check_d(self.d_filled_mm))
        if self.filled is not None:
            f = np.asarray(self.filled, dtype=bool)
            if f.shape != np.shape(self.targets_mm)[:2]:
                raise InputError("IK", "filled", f"mask shape {f.shape} does not match the targets' "
                                 f"{np.shape(self.targets_mm)[:2]}")
            object.__setattr__(self, "filled", f if f.any() else None)

    def filled_row(self, i: int) -> np.ndarray | None:
        """``(|J'|,)`` filled marks of frame ``i`` (``None`` when nothing is filled)."""
        return None if self.filled is None else self.filled[i]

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
                       prior_mm=None if self.prior_mm is None else self.prior_mm[rows],
                       prior_inv_s=None if self.prior_inv_s is None else self.prior_inv_s[rows])

    def prior_at(self, i: int) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``(μ, 1/s)`` of frame row ``i`` (``(None, None)`` without a prior)."""
        if self.prior_mm is None or self.prior_inv_s is None:
            return None, None
        return self.prior_mm[i], self.prior_inv_s[i]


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
                          d_filled_mm=problem.d_filled_mm if problem.filled is not None else None)
