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

from .alignment import Rigid, rigid_fit
from .anchors import Anchor
from .correspondence import Correspondence, Energy, MatchRecord
from .costs import energy_terms, pair_terms
from .dense import dense_maps
from .dp import solve_chain
from .errors import MatchingInputError
from .graph import build_graph
from .handedness import Handedness, mirror_image, mirror_test
from .invariant import invariant_map
from .icm import icm
from .neighbours import neighbour_table
from .params import MatchParams
from .problem import Features, chain_problem, node_costs
from .rate import convert, resample
from .timemap import first_pass
from .trws import trws
from .diagnostics import diagnose
from .decode import monotone_chains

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


def _pins(at_rate: Sequence[Anchor], given: Sequence[Anchor], joints: Sequence[str], nm: int, nc: int, s0: int,
          k0: int, s_in0: int, k_in0: int, ns_in: int, nk_in: int) -> dict:
    """``{(joint index, suit row): kimono row}`` at the matching rate; ``given`` are checked in the caller's frames."""
    pins: dict[tuple[int, int], int] = {}
    for i, (a, g) in enumerate(zip(at_rate, given)):
        if a.joint not in joints:
            raise MatchingInputError("anchors", f"anchors[{i}].joint", f"{a.joint!r} is not one of {list(joints)}")
        if not 0 <= int(g.suit_frame) - s_in0 < ns_in:
            raise MatchingInputError("anchors", f"anchors[{i}].suit_frame",
                                     f"{g.suit_frame} is outside the suit frames {s_in0}:{s_in0 + ns_in}")
        if not 0 <= int(g.kimono_frame) - k_in0 < nk_in:
            raise MatchingInputError("anchors", f"anchors[{i}].kimono_frame",
                                     f"{g.kimono_frame} is outside the kimono frames {k_in0}:{k_in0 + nk_in}")
        n = min(max(int(a.suit_frame) - s0, 0), nm - 1)
        c = min(max(int(a.kimono_frame) - k0, 0), nc - 1)
        pins[(list(joints).index(a.joint), n)] = c
    return pins


def match(suit: np.ndarray, kimono: np.ndarray, *, joints: Sequence[str], fps: float, suit_first_frame: int = 0,
          kimono_first_frame: int = 0, params: MatchParams | None = None, anchors: Sequence[Anchor] = (),
          solver: str = "trws", kimono_fps: float | None = None, up_axis: str = "z",
          reference: str | None = None, mirror_pairs: Sequence[tuple[str, str]] = ()) -> Correspondence:
    """Match two performances of the same act on their visible joints (the paper's STEP 2).

    Parameters
    ----------
    suit, kimono:
        ``(Nm, J, 3)`` and ``(Nc, J, 3)`` mm, NaN for missing samples, same joints in the same
        order, already cropped; the suit at ``fps``, the kimono at ``kimono_fps`` (default
        ``fps``). Both are resampled to the matching rate :attr:`MatchParams.rate`
        (:mod:`matching.rate`); the result speaks each take's own frames.
    joints:
        Names of the ``J`` joint columns.
    suit_first_frame, kimono_first_frame:
        File frame numbers of row 0, so that the result speaks the files' frame numbers.
    params:
        :class:`MatchParams` (default :meth:`MatchParams.default`).
    anchors:
        Known pairs (file frame numbers at each take's own rate); a pinned node has exactly one
        candidate.
    solver:
        ``"trws"`` (TRW-S then ICM, the paper) or ``"dp"`` (exact for one shared time warp).
    up_axis:
        The vertical axis of both takes (``"x"``, ``"y"`` or ``"z"``): the turn of the rigid
        alignment (:mod:`matching.alignment`) is about it.
    reference:
        The joint onto which the IK translates the matched suit pose (the rig's reference, the
        head), one of ``joints``; the disagree flag (:mod:`matching.diagnostics`) judges the map
        by the posture seen from it. ``None``: the frame's mean joint stands in.
    mirror_pairs:
        ``(left, right)`` pairs of ``joints`` (e.g. the wrists and the ankles). With them, and
        unless :attr:`MatchParams.mirror` is ``"off"``, the kimono take is tested for being the
        suit take's mirror image (:mod:`matching.handedness`, at the matching rate) and, if it is
        (or ``mirror`` says so), matched against that mirror image (:attr:`Correspondence.handedness`;
        its note joins the notes).

    Raises
    ------
    MatchingInputError
        Bad input, named by source, field and problem.
    """
    t0 = time.perf_counter()
    suit = np.asarray(suit, dtype=float)
    kimono = np.asarray(kimono, dtype=float)
    kfps = float(fps if kimono_fps is None else kimono_fps)
    _check(suit, kimono, joints, fps, solver)
    if not (kfps > 0 and math.isfinite(kfps)):
        raise MatchingInputError("kimono_fps", "kimono_fps", f"must be positive, got {kimono_fps!r}")
    if up_axis not in ("x", "y", "z"):
        raise MatchingInputError("up_axis", "up_axis", f"must be x, y or z, got {up_axis!r}")
    up = "xyz".index(up_axis)
    if reference is not None and reference not in joints:
        raise MatchingInputError("reference", "reference", f"{reference!r} is not one of the joints {list(joints)}")
    ref = None if reference is None else list(joints).index(reference)
    pairs = []
    for pair in mirror_pairs:
        if len(pair) != 2 or pair[0] == pair[1] or any(j not in joints for j in pair):
            raise MatchingInputError("mirror_pairs", "mirror_pairs",
                                     f"{pair!r} is not a (left, right) pair of two of the joints {list(joints)}")
        pairs.append((list(joints).index(pair[0]), list(joints).index(pair[1])))
    P = MatchParams.default() if params is None else params
    P.validate()
    rate = float(P.rate)
    s_in0, k_in0 = int(suit_first_frame), int(kimono_first_frame)
    suit_in = np.where(np.isnan(suit).any(axis=2, keepdims=True), np.nan, suit)
    kimono_in = np.where(np.isnan(kimono).any(axis=2, keepdims=True), np.nan, kimono)
    suit, s0 = resample(suit_in, float(fps), s_in0, rate)
    kimono, k0 = resample(kimono_in, kfps, k_in0, rate)
    for name, a in (("suit", suit), ("kimono", kimono)):
        if a.shape[0] < 2:
            raise MatchingInputError(name, "frames", f"fewer than 2 frames at the matching rate {rate:g} fps")
    nm, nc, J = suit.shape[0], kimono.shape[0], suit.shape[1]
    at_rate = [Anchor(a.joint, int(round(float(convert(a.suit_frame, fps, rate)))),
                      int(round(float(convert(a.kimono_frame, kfps, rate))))) for a in anchors]
    pins = _pins(at_rate, anchors, joints, nm, nc, s0, k0, s_in0, k_in0, suit_in.shape[0], kimono_in.shape[0])
    hand = Handedness.not_tested()
    if P.mirror != "off" and pairs:
        hand = mirror_test(suit, kimono, pairs, up, ref).set_by(P.mirror)
        if hand.mirrored:  # the act performed to the other side: match it against the suit's mirror image
            suit = mirror_image(suit, pairs, up)
    feats = Features.of(suit, kimono)

    rigid = Rigid.identity(up)
    if P.global_alignment:
        tau0 = invariant_map(suit, kimono, feats.suit_speed, feats.kimono_speed, up=up, w_d=P.w_d, w_v=P.w_v,
                             step_cost=J * P.first_pass_w_c1)
        rigid = rigid_fit(suit, kimono, tau0, up)
    kim = rigid.to_suit(kimono)
    if P.time_map == "dp":
        tau = first_pass(suit, kim, feats, P, pins)
        if P.global_alignment:
            new = rigid_fit(suit, kimono, tau, up)
            moved = new.moved_mm(rigid, suit)
            rigid = new
            kim = rigid.to_suit(kimono)
            if moved > P.realign_mm:  # the time map saw a different alignment: redo it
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
            # ICM starts from the best, by the MRF energy, of the TRW-S labelling, the first-pass
            # map τ and the exact shared-warp chain (the dp solver's labels); each is nearest-candidate
            lab, unary = chain_problem(suit, kim, feats, tau, frames, costs, pins=pins, **w)
            shared = solve_chain(lab, unary, a1=J * P.w_c1, a2=J * P.w_c2, sigma=sigma).labels.astype(float)
            best = decoded
            for guess in (tau, shared):
                near = np.abs(g.labels - np.repeat(guess, J)[:, None]) + np.where(g.real, 0.0, np.inf)
                alt = near.argmin(axis=1)
                e_alt = energy_terms(g, alt)["total"]
                if e_alt < best:
                    start, best = alt, e_alt
        choice, sweeps = icm(g, start, table=table)
        choice, rounds = monotone_chains(g, choice)
        terms = energy_terms(g, choice)
        trws_decoded: float | None = float(decoded)
        labels = g.labels[np.arange(g.n_nodes), choice].reshape(nm, J).T.copy()
        lower_bound = float(res.lower_bound)
        iterations = int(res.iterations + sweeps + rounds)
    else:
        lab, unary = chain_problem(suit, kim, feats, tau, frames, costs, pins=pins, **w)
        ch = solve_chain(lab, unary, a1=J * P.w_c1, a2=J * P.w_c2, sigma=sigma)
        y = ch.labels.astype(float)
        unit_cont, unit_cross = pair_terms(np.diff(y), 1.0, 1.0, sigma)  # the weights are shared by the chain
        cont, cross = float(J * P.w_c1 * unit_cont.sum()), float(J * P.w_c2 * unit_cross.sum())
        data = ch.energy - cont - cross
        terms = {"data": data, "continuity": cont, "crossing": cross, "cross_joint": 0.0, "total": ch.energy}
        trws_decoded = None
        labels = np.repeat(ch.labels[None, :], J, axis=0)
        lower_bound = float(ch.energy)  # exact for the shared-warp model
        iterations = 1
    energy = Energy(**terms, gap=float(terms["total"] - lower_bound),
                    trws_decoded=trws_decoded)
    crossings = int((np.diff(labels, axis=1) < 0).sum())
    k2s, s2k = dense_maps(labels, nc, int(P.smooth_frames) if P.time_map == "dp" else 1)
    diag = diagnose(suit, kim, k2s, rate, up, ref)

    # back to each take's own frames: suit frames at fps, kimono frames at kimono_fps
    S = np.arange(s_in0, s_in0 + suit_in.shape[0])
    K = np.arange(k_in0, k_in0 + kimono_in.shape[0])
    u = convert(S, fps, rate) - s0  # matching-rate suit row of every suit frame
    v = convert(K, kfps, rate) - k0
    s2k_out = convert(np.interp(u, np.arange(nm), s2k) + k0, rate, kfps)
    k2s_out = convert(np.interp(v, np.arange(nc), k2s) + s0, rate, fps)
    nearest_u = np.clip(np.rint(u), 0, nm - 1).astype(np.int64)
    nearest_v = np.clip(np.rint(v), 0, nc - 1).astype(np.int64)
    lab = labels[:, nearest_u]
    lab_out = np.where(lab >= 0, np.rint(convert(lab + k0, rate, kfps)), -1).astype(np.int64)
    for a in anchors:  # a pin is exact in the caller's frames
        lab_out[list(joints).index(a.joint), int(a.suit_frame) - s_in0] = int(a.kimono_frame)
    rec = MatchRecord(params=P, anchors=tuple((a.joint, int(a.suit_frame), int(a.kimono_frame)) for a in anchors),
                      reference=reference)
    return Correspondence(
        joints=tuple(joints), suit_frames=S, kimono_frames=K, labels=lab_out, kimono_to_suit=k2s_out,
        suit_to_kimono=s2k_out, fps=float(fps), kimono_fps=kfps, match_fps=rate, offset_mm=rigid.offset_mm,
        yaw_deg=float(rigid.yaw_deg), up_axis=up_axis, confidence=diag.confidence[nearest_v],
        flags=diag.flags[nearest_v], energy=energy, lower_bound=lower_bound, crossings=crossings,
        iterations=iterations, seconds=time.perf_counter() - t0, solver=solver, params=rec,
        notes=((hand.note,) if hand.note else ()) + tuple(diag.notes), handedness=hand)
