"""The public entry point :func:`match`: suit and kimono trajectories in, a Correspondence out.

Pipeline (each step in its own module):

1. validate the input (shapes, joints, missing data, weights, anchors);
2. global alignment (:mod:`matching.alignment`) and the first-pass time map ``τ``
   (:mod:`matching.timemap`) when the preset asks for them;
3. candidates (eq. 1, :mod:`matching.candidates`) and data costs (eq. 10, :mod:`matching.costs`);
4. the MRF (:mod:`matching.graph`, eq. 11-13) minimised by TRW-S (:mod:`matching.trws`) then ICM
   (:mod:`matching.icm`), or the exact shared-warp chain (:mod:`matching.dp`);
5. the dense monotone map (:mod:`matching.dense`).

Frame numbers in and out are the files' own (``suit_first_frame`` / ``kimono_first_frame`` are the
file frame numbers of row 0); eq. 1 and eq. 11 use crop-relative indices (row numbers), so the
paper's ``|n_m - n_c|`` compares the moments since the start of each crop.
"""

from __future__ import annotations

import logging
import math
import time
from typing import Sequence

import numpy as np

from .alignment import centroid_offset, paired_offset
from .anchors import Anchor
from .correspondence import Correspondence
from .costs import energy_terms
from .dense import dense_maps
from .dp import solve_chain
from .errors import MatchingInputError
from .graph import build_graph
from .icm import icm
from .neighbours import neighbour_table
from .params import MatchParams
from .problem import Features, chain_problem, node_costs
from .timemap import first_pass
from .trws import trws

log = logging.getLogger(__name__)

SOLVERS = ("trws", "dp")


def _check(suit: np.ndarray, kimono: np.ndarray, joints: Sequence[str], fps: float, solver: str) -> None:
    if len(joints) == 0:
        raise MatchingInputError("joints", "joints", "no visible joint in common between the takes; nothing to match")
    for name, a in (("suit", suit), ("kimono", kimono)):
        if a.ndim != 3 or a.shape[2] != 3:
            raise MatchingInputError(name, "positions", f"must have shape (frames, joints, 3), got {a.shape}")
        if a.shape[1] != len(joints):
            raise MatchingInputError(name, "joints", f"{len(joints)} joint names for {a.shape[1]} joint columns")
        if a.shape[0] < 2:
            raise MatchingInputError(name, "frames", f"need at least 2 frames to match, got {a.shape[0]}")
        for j, jn in enumerate(joints):
            if np.isnan(a[:, j, 0]).all():
                raise MatchingInputError(name, f"joints.{jn}", "every sample of this joint is missing")
    if not (fps > 0 and math.isfinite(fps)):
        raise MatchingInputError("fps", "fps", f"must be positive, got {fps!r}")
    if solver not in SOLVERS:
        raise MatchingInputError("solver", "solver", f"unknown solver {solver!r}; use one of {', '.join(SOLVERS)}")


def _pins(anchors: Sequence[Anchor], joints: Sequence[str], nm: int, nc: int, s0: int, k0: int) -> dict:
    pins: dict[tuple[int, int], int] = {}
    for i, a in enumerate(anchors):
        if a.joint not in joints:
            raise MatchingInputError("anchors", f"anchors[{i}].joint", f"{a.joint!r} is not one of {list(joints)}")
        n, c = int(a.suit_frame) - s0, int(a.kimono_frame) - k0
        if not 0 <= n < nm:
            raise MatchingInputError("anchors", f"anchors[{i}].suit_frame",
                                     f"{a.suit_frame} is outside the suit frames {s0}:{s0 + nm}")
        if not 0 <= c < nc:
            raise MatchingInputError("anchors", f"anchors[{i}].kimono_frame",
                                     f"{a.kimono_frame} is outside the kimono frames {k0}:{k0 + nc}")
        pins[(list(joints).index(a.joint), n)] = c
    return pins


def match(suit: np.ndarray, kimono: np.ndarray, *, joints: Sequence[str], fps: float, suit_first_frame: int = 0,
          kimono_first_frame: int = 0, params: MatchParams | None = None, anchors: Sequence[Anchor] = (),
          solver: str = "trws") -> Correspondence:
    """Match two performances of the same act on their visible joints (the paper's STEP 2).

    Parameters
    ----------
    suit, kimono:
        ``(Nm, J, 3)`` and ``(Nc, J, 3)`` mm, NaN for missing samples, same joints in the same
        order, both at ``fps`` and already cropped.
    joints:
        Names of the ``J`` joint columns.
    suit_first_frame, kimono_first_frame:
        File frame numbers of row 0, so that the result speaks the files' frame numbers.
    params:
        :class:`MatchParams` (default :meth:`MatchParams.default`).
    anchors:
        Known pairs (file frame numbers); a pinned node has exactly one candidate.
    solver:
        ``"trws"`` (TRW-S then ICM, the paper) or ``"dp"`` (exact for one shared time warp).

    Raises
    ------
    MatchingInputError
        Bad input, named by source, field and problem.
    """
    t0 = time.perf_counter()
    suit = np.asarray(suit, dtype=float)
    kimono = np.asarray(kimono, dtype=float)
    _check(suit, kimono, joints, fps, solver)
    P = MatchParams.default() if params is None else params
    P.validate()
    nm, nc, J = suit.shape[0], kimono.shape[0], suit.shape[1]
    suit = np.where(np.isnan(suit).any(axis=2, keepdims=True), np.nan, suit)
    kimono = np.where(np.isnan(kimono).any(axis=2, keepdims=True), np.nan, kimono)
    pins = _pins(anchors, joints, nm, nc, int(suit_first_frame), int(kimono_first_frame))
    feats = Features.of(suit, kimono)

    offset = np.zeros(3)
    if P.global_alignment:
        offset = centroid_offset(suit, kimono)
    kim = kimono - offset
    if P.time_map == "dp":
        tau = first_pass(suit, kim, feats, P, pins)
        if P.global_alignment:
            step = paired_offset(suit, kim, tau)
            offset = offset + step
            kim = kimono - offset
            if float(np.linalg.norm(step)) > P.realign_mm:  # the time map saw a different offset: redo it
                tau = first_pass(suit, kim, feats, P, pins)
        sigma = np.diff(tau)
    else:
        tau = np.arange(nm, dtype=float)
        sigma = np.ones(nm - 1)

    w = dict(w_d=P.w_d, w_f=P.w_f, w_v=P.w_v, w_chi=P.w_chi)
    frames, costs = node_costs(suit, kim, feats, tau, k=P.k, max_distance=P.max_distance, pins=pins, **w)
    if solver == "trws":
        g = build_graph(frames, costs, w_c1=P.w_c1, w_c2=P.w_c2, w_o=P.w_o, sigma=sigma)
        table = neighbour_table(g)
        res = trws(g, iterations=int(P.iterations), tolerance=P.tolerance, table=table,
                   bound_every=int(P.bound_every) or max(int(P.iterations), 1))
        start = res.choice
        decoded = energy_terms(g, start)["total"]
        if P.time_map == "dp":
            # ICM starts from the better of the TRW-S labelling and the first-pass map τ
            near = np.abs(g.labels - np.repeat(tau, J)[:, None]) + np.where(g.real, 0.0, np.inf)
            alt = near.argmin(axis=1)
            if energy_terms(g, alt)["total"] < decoded:
                start = alt
        choice, sweeps = icm(g, start, table=table)
        energy = energy_terms(g, choice)
        energy["trws_decoded"] = decoded
        labels = g.labels[np.arange(g.n_nodes), choice].reshape(nm, J).T.copy()
        lower_bound = float(res.lower_bound)
        iterations = int(res.iterations + sweeps)
    else:
        lab, unary = chain_problem(suit, kim, feats, tau, frames, costs, pins=pins, **w)
        ch = solve_chain(lab, unary, a1=J * P.w_c1, a2=J * P.w_c2, sigma=sigma)
        y = ch.labels.astype(float)
        d = np.diff(y)
        cont = float(J * P.w_c1 * np.abs(d - sigma).sum())
        cross = float(J * P.w_c2 * np.maximum(0.0, -d).sum())
        data = ch.energy - cont - cross
        energy = {"data": data, "continuity": cont, "crossing": cross, "cross_joint": 0.0, "total": ch.energy}
        labels = np.repeat(ch.labels[None, :], J, axis=0)
        lower_bound = float(ch.energy)  # exact for the shared-warp model
        iterations = 1
    energy["gap"] = float(energy["total"] - lower_bound)
    crossings = int((np.diff(labels, axis=1) < 0).sum())
    k2s, s2k = dense_maps(labels, nc, int(P.smooth_frames) if P.time_map == "dp" else 1)
    s0, k0 = int(suit_first_frame), int(kimono_first_frame)
    rec = P.as_dict()
    rec["anchors"] = [[a.joint, int(a.suit_frame), int(a.kimono_frame)] for a in anchors]
    rec["time_map"] = P.time_map
    return Correspondence(
        joints=tuple(joints), suit_frames=np.arange(s0, s0 + nm), kimono_frames=np.arange(k0, k0 + nc),
        labels=labels + k0, kimono_to_suit=k2s + s0, suit_to_kimono=s2k + k0, fps=float(fps), offset_mm=offset,
        energy=energy, lower_bound=lower_bound, crossings=crossings, iterations=iterations,
        seconds=time.perf_counter() - t0, solver=solver, params=rec)
