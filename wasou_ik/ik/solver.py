"""The IK solver seam: solvers chosen by name (the types are in :mod:`.solution`).

=================  ======================================================================
name               solver
=================  ======================================================================
``frame``          IPOPT per frame, warm-started (:mod:`.per_frame`; the default)
``trajectory``     IPOPT over overlapping windows with angle smoothness (:mod:`.trajectory`)
``cobyla``         the paper's COBYLA (§7.2), derivative-free, seconds per frame (:mod:`.cobyla`)
=================  ======================================================================

Every solver answers an :class:`~.solution.IKProblem` with one :class:`~.solution.FrameSolution`
per frame (``solve``) or a :class:`~.result.Reconstruction` (``reconstruct``).
"""

from __future__ import annotations

from typing import Callable

import casadi as ca

from ..errors import InputError
from .cobyla import CobylaSolver
from .layout import QLayout
from .per_frame import FrameSolver
from .posture import PostureWeights
from .problem import FrameModel
from .solution import FrameSolution, IKProblem, IKSolver, assemble, check_d
from .trajectory import TrajectorySolver

__all__ = ["SOLVERS", "make_solver", "FrameSolution", "IKProblem", "IKSolver", "assemble", "check_d"]


#: Solver names, in the order the CLI lists them.
SOLVERS: tuple[str, ...] = ("frame", "trajectory", "cobyla")


def make_solver(name: str, fk: ca.Function, layout: QLayout, joints: tuple[str, ...], visible: tuple[str, ...],
                weights: PostureWeights, *, settings: object = None, window: int = 20, overlap: int = 6,
                progress: Callable[[int], None] | None = None, shared_prior_shift: bool = False) -> IKSolver:
    """The solver ``name`` of :data:`SOLVERS` on one actor (``fk``, ``layout``) and rig.

    ``weights`` are the posture term's (:meth:`.posture.PostureWeights.for_rig`: the rig's own);
    ``settings`` (:class:`.per_frame.IpoptSettings`) configure the IPOPT solvers,
    ``window``/``overlap`` the trajectory windows; ``progress(done)`` is called after each frame;
    ``shared_prior_shift`` builds the IPOPT solvers' prior term with the common offset of a filled
    head (:class:`.problem.FrameModel`; give it when :meth:`.solution.IKProblem.has_prior_shift`).
    """
    if name not in SOLVERS:
        raise InputError("IK", "solver", f"must be one of {', '.join(SOLVERS)}, got {name!r}")
    if name == "cobyla":
        return CobylaSolver(FrameModel(fk, layout, joints, visible, weights), fk)
    fs = FrameSolver(fk, layout, joints, visible, weights, settings, progress=progress,  # type: ignore[arg-type]
                     shared_prior_shift=shared_prior_shift)
    if name == "frame":
        return fs
    if window < 3:
        raise InputError("IK", "window", f"must be at least 3 frames, got {window}")
    return TrajectorySolver(fs, window=window, overlap=overlap)
