"""Solvers against second implementations: brute-force messages, brute-force optima, exact chains."""

import itertools

import numpy as np
import pytest

from matching import distance_transform as dtf
from matching.costs import energy_terms
from matching.dp import solve_chain
from matching.graph import build_graph
from matching.icm import icm
from matching.trws import trws


@pytest.mark.parametrize("seed", range(5))
def test_min_convolution_equals_quadratic_minimum(seed):
    rng = np.random.default_rng(seed)
    R, K = 40, 9
    xs = np.array([np.sort(rng.choice(40, K, replace=False)) for _ in range(R)])
    ys = np.array([np.sort(rng.choice(40, K, replace=False)) for _ in range(R)])
    h = rng.normal(0, 20, (R, K))
    a1, a2 = rng.uniform(0, 9, R), rng.uniform(0, 9, R)
    sigma = rng.choice([0.0, 1.0, 0.4, 1.3, 2.0, 2.6], R)
    back = rng.integers(0, 2, R).astype(bool)
    p = dtf.plan(xs, ys, a1, a2, sigma, back)
    m = dtf.apply(p, h, xs.astype(float), ys.astype(float))
    for r in range(R):
        ref = dtf.brute_force(xs[r], ys[r], h[r], a1[r], a2[r], sigma[r], back[r])
        assert np.allclose(m[r], ref, atol=1e-9)


def random_graph(rng, J, nm, K, w_o=3.0):
    frames = [np.array([np.sort(rng.choice(12, K, replace=False)) for _ in range(nm)]) for _ in range(J)]
    costs = [rng.uniform(0, 40, (nm, K)) for _ in range(J)]
    return build_graph(frames, costs, w_c1=8.0, w_c2=5.0, w_o=w_o, sigma=rng.uniform(0.0, 2.0, nm - 1))


def brute(g):
    best = np.inf
    for c in itertools.product(range(g.n_labels), repeat=g.n_nodes):
        best = min(best, energy_terms(g, np.array(c))["total"])
    return best


@pytest.mark.parametrize("seed", range(8))
def test_trws_icm_reaches_brute_force_optimum_and_bound_is_below(seed):
    rng = np.random.default_rng(100 + seed)
    g = random_graph(rng, J=2, nm=4, K=3)  # 8 nodes, 3^8 labellings, cycles through cross edges
    res = trws(g, iterations=20, bound_every=1)
    choice, _ = icm(g, res.choice)
    e = energy_terms(g, choice)["total"]
    opt = brute(g)
    assert all(b <= opt + 1e-6 for b in res.bounds)
    assert res.lower_bound <= e + 1e-9
    assert e == pytest.approx(opt, abs=1e-9)


def test_bound_never_exceeds_energy_on_a_larger_problem():
    rng = np.random.default_rng(7)
    J, nm, K = 3, 60, 25
    frames = [np.array([np.sort(rng.choice(200, K, replace=False)) for _ in range(nm)]) for _ in range(J)]
    costs = [rng.uniform(0, 500, (nm, K)) for _ in range(J)]
    g = build_graph(frames, costs, w_c1=30.0, w_c2=20.0, w_o=10.0)
    res = trws(g, iterations=8, bound_every=1)
    choice, _ = icm(g, res.choice)
    e = energy_terms(g, choice)["total"]
    assert len(res.bounds) >= 2
    assert max(res.bounds) <= e
    assert energy_terms(g, choice)["total"] <= energy_terms(g, res.choice)["total"] + 1e-9  # ICM never worsens


def test_chain_dp_equals_brute_force():
    rng = np.random.default_rng(3)
    nm, L = 5, 4
    labels = np.array([np.sort(rng.choice(15, L, replace=False)) for _ in range(nm)])
    unary = rng.uniform(0, 30, (nm, L))
    sigma = rng.uniform(0, 2, nm - 1)
    res = solve_chain(labels, unary, a1=6.0, a2=4.0, sigma=sigma)
    best, arg = np.inf, None
    for c in itertools.product(range(L), repeat=nm):
        y = labels[np.arange(nm), c].astype(float)
        d = np.diff(y)
        e = unary[np.arange(nm), c].sum() + (6.0 * np.abs(d - sigma) + 4.0 * np.maximum(0, -d)).sum()
        if e < best:
            best, arg = e, y
    assert res.energy == pytest.approx(best)
    assert np.array_equal(res.labels, arg)


def test_single_chain_trws_is_exact_after_one_sweep():
    # a tree: TRW-S = exact min-sum BP, bound equals the optimum
    rng = np.random.default_rng(11)
    g = random_graph(rng, J=1, nm=7, K=3, w_o=0.0)
    res = trws(g, iterations=1)
    opt = brute(g)
    assert res.lower_bound == pytest.approx(opt, abs=1e-9)
    assert energy_terms(g, res.choice)["total"] == pytest.approx(opt, abs=1e-9)


@pytest.mark.parametrize("table_bytes", [10, 2**30])  # binary-search fallback and rank tables
def test_node_plans_match_binary_search_plans(table_bytes):
    rng = np.random.default_rng(21)
    N, K, R = 30, 8, 300
    labels = np.sort(np.array([rng.choice(60, K, replace=False) for _ in range(N)]), axis=1)
    labels[3, -2:] = labels[3, -3]  # padding repeats the last real label
    src, dst = rng.integers(0, N, R), rng.integers(0, N, R)
    a1, a2 = rng.uniform(0, 5, R), rng.uniform(0, 5, R)
    sg = rng.choice([0.0, 1.0, 0.4, 1.6, 2.3], R)
    bw = rng.integers(0, 2, R).astype(bool)
    ref = dtf.plan(labels[src], labels[dst], a1, a2, sg, bw, width=3)
    got = dtf.plan_nodes(labels, src, dst, a1, a2, sg, bw, width=3, table_bytes=table_bytes)
    for f in ("ip", "is_", "iw", "cw", "alpha_p", "beta_p", "alpha_s", "beta_s"):
        assert np.array_equal(getattr(ref, f), getattr(got, f)), f


def brute_all(g):
    """Exact minimum by enumerating every labelling at once (vectorised energy)."""
    n = g.n_nodes
    c = np.array(list(itertools.product(range(g.n_labels), repeat=n)))  # (L^n, n)
    lab = g.labels[np.arange(n), c].astype(float)
    e = g.unary[np.arange(n), c].sum(axis=1)
    d = lab[:, g.ev] - lab[:, g.eu]
    e += (g.a1 * np.abs(d - g.sigma) + g.a2 * np.maximum(0.0, -d)).sum(axis=1)
    return float(e.min())


@pytest.mark.parametrize("segment", [None, 2])
@pytest.mark.parametrize("seed", range(4))
def test_trws_bound_converges_to_the_optimum_lp_is_tight(seed, segment):
    # every pairwise term is convex in the label difference, hence submodular on sorted labels,
    # so the LP relaxation is tight: the TRW bound must reach the optimum, not stall below it
    rng = np.random.default_rng(500 + seed)
    J, nm, K = 3, 3, 3  # cross-joint triangles: a graph with cycles
    frames = [np.array([np.sort(rng.choice(12, K, replace=False)) for _ in range(nm)]) for _ in range(J)]
    costs = [rng.uniform(0, 40, (nm, K)) for _ in range(J)]
    g = build_graph(frames, costs, w_c1=8.0, w_c2=5.0, w_o=3.0, sigma=rng.uniform(0.0, 2.0, nm - 1))
    opt = brute_all(g)
    res = trws(g, iterations=60, bound_every=0, segment=segment)
    assert res.lower_bound == pytest.approx(opt, abs=1e-7)
    assert energy_terms(g, icm(g, res.choice)[0])["total"] == pytest.approx(opt, abs=1e-7)


@pytest.mark.parametrize("seed", range(4))
def test_segmented_order_bound_below_brute_force_optimum(seed):
    rng = np.random.default_rng(200 + seed)
    g = random_graph(rng, J=2, nm=5, K=3)  # segments of 2 frames: boundary edges point backwards
    opt = brute_all(g)
    res = trws(g, iterations=15, bound_every=1, segment=2)
    assert all(b <= opt + 1e-9 for b in res.bounds)
    assert res.bounds[-1] >= res.bounds[0] - 1e-9
    choice, _ = icm(g, res.choice)
    assert energy_terms(g, choice)["total"] == pytest.approx(opt, abs=1e-9)


def test_messages_with_constants_on_the_fly_equal_cached(monkeypatch):
    from matching.trws import TRWS

    rng = np.random.default_rng(9)
    J, nm, K = 3, 40, 12
    frames = [np.array([np.sort(rng.choice(90, K, replace=False)) for _ in range(nm)]) for _ in range(J)]
    costs = [rng.uniform(0, 300, (nm, K)) for _ in range(J)]
    g = build_graph(frames, costs, w_c1=30.0, w_c2=20.0, w_o=10.0, sigma=rng.uniform(0.0, 2.0, nm - 1))
    cached = TRWS(g, segment=8)
    monkeypatch.setattr(TRWS, "cache_bytes", 0)
    fly = TRWS(g, segment=8)
    assert cached.constants_cached and not fly.constants_cached
    for _ in range(3):
        cached.sweep()
        fly.sweep()
    assert np.allclose(cached.msg, fly.msg, rtol=0, atol=1e-9)
    assert cached.lower_bound() == pytest.approx(fly.lower_bound(), abs=1e-8)


@pytest.mark.parametrize("seed", range(3))
def test_chain_moves_skip_settled_joints_and_reuse_plans_with_the_same_result(seed, monkeypatch):
    """Chain moves that skip joints nothing changed for, with cached chain look-ups, against the plain
    loop (every joint re-solved every round, look-ups rebuilt): same labelling, same energy."""
    from matching import decode

    rng = np.random.default_rng(40 + seed)
    J, nm, K = 4, 80, 20
    frames = [np.array([np.sort(rng.choice(150, K, replace=False)) for _ in range(nm)]) for _ in range(J)]
    costs = [rng.uniform(0, 400, (nm, K)) for _ in range(J)]
    g = build_graph(frames, costs, w_c1=30.0, w_c2=20.0, w_o=8.0, sigma=rng.uniform(0.5, 1.5, nm - 1))
    start, _ = icm(g, trws(g, iterations=3).choice)

    def plain(choice):
        choice = choice.copy()
        for _ in range(50):
            changed = False
            for j in range(J):
                lab, un, sigma, a1, a2 = decode._chain_of(g, j, choice)
                nodes = np.arange(nm) * J + j
                res = solve_chain(lab, un, a1=a1, a2=a2, sigma=sigma)
                if res.energy < decode._chain_energy(lab, un, choice[nodes], sigma, a1, a2) - 1e-9 * max(1.0, res.energy):
                    choice[nodes] = np.argmax((lab == res.labels[:, None]) & g.real[nodes], axis=1)
                    changed = True
            if not changed:
                return choice

    want = plain(start)
    plans = []
    real_plan = decode.chain_plan
    monkeypatch.setattr(decode, "chain_plan", lambda *a, **k: plans.append(1) or real_plan(*a, **k))
    got, _ = decode.monotone_chains(g, start)
    assert np.array_equal(got, want)
    assert energy_terms(g, got)["total"] <= energy_terms(g, start)["total"]
    assert len(plans) == J  # one plan per joint, reused
    monkeypatch.setattr(decode, "PLAN_BYTES", 0)  # no room for plans: rebuilt, same answer
    assert np.array_equal(decode.monotone_chains(g, start)[0], want)


@pytest.mark.parametrize("seed", range(3))
def test_chain_block_energy_is_the_full_energy_up_to_a_constant(seed):
    """Known answer for the chain moves' block (every joint coupled to every other, as in the matching
    graph): changing joint j's labels changes the MRF energy by exactly the change of j's chain energy
    (data + time terms + every cross-joint term to the other joints' fixed labels)."""
    from matching import decode

    rng = np.random.default_rng(70 + seed)
    J, nm, K = 4, 30, 10
    frames = [np.array([np.sort(rng.choice(60, K, replace=False)) for _ in range(nm)]) for _ in range(J)]
    costs = [rng.uniform(0, 300, (nm, K)) for _ in range(J)]
    g = build_graph(frames, costs, w_c1=30.0, w_c2=20.0, w_o=8.0, sigma=rng.uniform(0.5, 1.5, nm - 1))
    a = rng.integers(0, K, g.n_nodes)
    for j in range(J):
        nodes = np.arange(nm) * J + j
        b = a.copy()
        b[nodes] = rng.integers(0, K, nm)
        lab, un, sigma, a1, a2 = decode._chain_of(g, j, a)
        block = decode._chain_energy(lab, un, b[nodes], sigma, a1, a2) - decode._chain_energy(lab, un, a[nodes], sigma, a1, a2)
        full = energy_terms(g, b)["total"] - energy_terms(g, a)["total"]
        assert block == pytest.approx(full, rel=1e-9, abs=1e-6)
