"""Benchmark: actor forward kinematics and the suit fit θ_M(n) on CMU 131_01.

1. FK for one configuration: the generated CasADi function (numeric call) and Pinocchio
   (``framesForwardKinematics`` + reading the rig frames, i.e. ``ActorModel.positions_mm``);
   median of ``--repeat`` timed batches, their ratio, and their agreement.
2. Suit fit of ``../shared/data/cmu_131/131_01.bvh`` (994 frames) by ``fit_suit`` (projected
   Levenberg–Marquardt on Pinocchio Jacobians, warm-started): ms per frame (median of ``--runs``),
   target <= 2 ms per frame. Baseline measured in the same run: the same per-frame problem solved
   by IPOPT on the CasADi FK (exact derivatives, warm-started, quaternion-norm constraint) on the
   first ``--ipopt-frames`` frames. Prints residuals of both.

    python scripts/bench_actor.py [--repeat 2000] [--runs 3] [--ipopt-frames 60]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import casadi as ca
import numpy as np

from wasou_ik.actor import casadi_fk, fit_suit, generate_urdf_for_take, load_actor
from wasou_ik.io import load_take
from wasou_ik.rig import load_rig
from wasou_ik.units import m_to_mm, mm_to_m

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def time_batch(fn, n: int) -> float:
    """Seconds per call of ``fn`` over a batch of ``n`` calls."""
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def ipopt_fit(actor, take, frames: int) -> tuple[float, float]:
    """(ms per frame, max residual mm) of an IPOPT suit fit of the first ``frames`` frames."""
    fk = casadi_fk(actor)
    q = ca.MX.sym("q", actor.nq)
    target = ca.MX.sym("x", 3, actor.n_joints)
    nlp = {"x": q, "p": ca.vec(target), "f": ca.sumsqr(fk(q) - target), "g": ca.sumsqr(q[3:7])}
    solver = ca.nlpsol("suit", "ipopt", nlp, {"expand": True, "print_time": False,
                                              "ipopt.print_level": 0, "ipopt.tol": 1e-12,
                                              "ipopt.sb": "yes"})
    pos = mm_to_m(take.positions)
    first = fit_suit(actor, take.crop(take.first_frame, take.first_frame + 1)).q[0]
    x0, worst = first, 0.0
    t0 = time.perf_counter()
    for n in range(frames):
        sol = solver(x0=x0, p=ca.vec(ca.DM(pos[n].T)),
                     lbx=actor.lower, ubx=actor.upper, lbg=1.0, ubg=1.0)
        x0 = np.array(sol["x"]).ravel()
        worst = max(worst, float(np.linalg.norm(np.array(fk(x0)).T - pos[n], axis=1).max()))
    dt = (time.perf_counter() - t0) / frames
    return dt * 1000.0, float(m_to_mm(worst))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2000, help="FK calls per timed batch")
    ap.add_argument("--runs", type=int, default=3, help="timed runs (medians are printed)")
    ap.add_argument("--ipopt-frames", type=int, default=60, help="frames of the IPOPT baseline")
    args = ap.parse_args()
    rig = load_rig("paper25")
    path = DATA / "cmu_131" / "131_01.bvh"
    take = load_take(path, rig=rig)
    actor = load_actor(text=generate_urdf_for_take(take, rig), rig=rig)

    fk = casadi_fk(actor)
    rng = np.random.default_rng(0)
    q = actor.neutral()
    q[7:] = rng.uniform(-1, 1, actor.nq - 7)
    agree = float(np.abs(np.array(fk(q)).T * 1000.0 - actor.positions_mm(q)).max())
    t_ca = statistics.median(time_batch(lambda: fk(q), args.repeat) for _ in range(args.runs))
    t_pin = statistics.median(time_batch(lambda: actor.positions_mm(q), args.repeat) for _ in range(args.runs))
    print(f"FK, one configuration ({actor.nq} q, {actor.n_joints} joints), median of {args.runs} x {args.repeat} calls:")
    print(f"  CasADi fk(q)              {t_ca * 1e6:9.1f} us")
    print(f"  Pinocchio positions_mm(q) {t_pin * 1e6:9.1f} us")
    print(f"  ratio CasADi / Pinocchio  {t_ca / t_pin:9.2f}    agreement {agree:.1e} mm")

    runs = []
    fit = None
    for _ in range(args.runs):
        t0 = time.perf_counter()
        fit = fit_suit(actor, take)
        runs.append((time.perf_counter() - t0) / take.n_frames * 1000.0)
    ms = statistics.median(runs)
    ip_ms, ip_worst = ipopt_fit(actor, take, args.ipopt_frames)
    print(f"Suit fit of {path.name} ({take.n_frames} frames), median of {args.runs} runs:")
    print(f"  fit_suit (LM, Pinocchio Jacobians)  {ms:8.3f} ms/frame   (target <= 2 ms; "
          f"{'met' if ms <= 2.0 else 'NOT met'})   max residual {np.nanmax(fit.residual_mm):.5f} mm, "
          f"median {np.nanmedian(fit.residual_mm):.6f} mm, mean iterations {fit.iterations.mean():.2f}")
    print(f"  baseline IPOPT on CasADi FK         {ip_ms:8.3f} ms/frame   (first {args.ipopt_frames} frames)"
          f"   max residual {ip_worst:.5f} mm")
    print(f"  ratio IPOPT / fit_suit              {ip_ms / ms:8.1f}")


if __name__ == "__main__":
    main()
