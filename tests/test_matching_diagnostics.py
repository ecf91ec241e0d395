"""Time-map diagnostics, chain decoding and the new Correspondence fields (issue 11).

Known answers: the diagnostics are run on a kimono take that *is* the suit take (resampled with a
known warp), with maps that are right, frozen for a known second, or jump a known second.
"""

import itertools
import json
import math

import numpy as np
import pytest

from matching import Correspondence, Energy, MatchParams, MatchRecord, match
from matching.costs import energy_terms
from matching.decode import monotone_chains
from matching.diagnostics import DISAGREE, JUMP, LOW_CONFIDENCE, PLATEAU, diagnose, flag_ranges
from matching.icm import icm
from matching.warp import smooth_warp, warp_take
from matching_data import RATE, VISIBLE, real_visible


@pytest.fixture(scope="module")
def walk(shared_data):
    return real_visible(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)


def test_flag_ranges():
    assert flag_ranges(np.array([0, 1, 1, 0, 0, 1], bool)) == [(1, 3), (5, 6)]
    assert flag_ranges(np.zeros(4, bool)) == []


def test_right_map_is_not_flagged_and_is_confident(walk):
    w = smooth_warp(len(walk), amplitude=0.2, period=150.0, phase=0.5)
    kim = warp_take(walk, w, noise_mm=2.0, drop=0.1, rng=np.random.default_rng(0))
    d = diagnose(walk, kim, w, RATE)
    assert not d.flags.any()
    assert np.median(d.confidence) > 0.8


def test_frozen_map_while_moving_is_a_plateau(walk):
    kim = np.array(walk)
    s = np.arange(len(walk), dtype=float)
    a, n = 100, 60  # the map holds suit frame 100 for one second while the kimono walks on, then catches up
    s[a:a + n] = a
    d = diagnose(walk, kim, s, RATE)
    flagged = (d.flags & PLATEAU) != 0
    assert flagged[a + 15:a + n].all()
    assert not flagged[:a - 30].any() and not flagged[a + n + 30:].any()  # a window reaches 0.5 s beyond
    jump = (d.flags & JUMP) != 0  # catching up is a 1 s jump at a + n
    assert jump[a + n - 1:a + n + 1].all() and not jump[:a + n - 31].any() and not jump[a + n + 31:].any()


def test_skipped_second_is_a_jump(walk):
    kim = np.array(walk[:200])
    s = np.arange(200, dtype=float)
    s[120:] += 60.0  # one second of suit time skipped at kimono frame 120
    s = np.minimum(s, len(walk) - 1)
    d = diagnose(walk, kim, s, RATE)
    jump = (d.flags & JUMP) != 0
    assert jump[119:121].all()  # every 0.5 s window across the skip: frames 90 ... 150
    assert not jump[:120 - 31].any() and not jump[120 + 31:].any()
    assert ((d.flags & LOW_CONFIDENCE) != 0)[125:195].mean() > 0.8  # the suit elsewhere (the truth) fits better


def test_still_start_held_is_not_flagged(walk):
    """A kimono that stands still for 2 s before the walk, matched to suit frame 0 there: right, not flagged."""
    kim = np.concatenate([np.repeat(walk[:1], 120, axis=0), walk])
    s = np.concatenate([np.zeros(120), np.arange(len(walk), dtype=float)])
    d = diagnose(walk, kim, s, RATE)
    assert not (d.flags & (PLATEAU | JUMP)).any()


def _graph(rng, J=2, nm=5, K=3):
    from matching.graph import build_graph

    frames = [np.array([np.sort(rng.choice(12, K, replace=False)) for _ in range(nm)]) for _ in range(J)]
    costs = [rng.uniform(0, 40, (nm, K)) for _ in range(J)]
    return build_graph(frames, costs, w_c1=8.0, w_c2=5.0, w_o=3.0, sigma=rng.uniform(0.0, 2.0, nm - 1))


@pytest.mark.parametrize("seed", range(6))
def test_chain_moves_never_raise_the_energy_and_leave_no_better_joint_sequence(seed):
    """After the chain moves no change of one joint's whole label sequence lowers the energy (brute force)."""
    rng = np.random.default_rng(seed)
    g = _graph(rng)
    start, _ = icm(g, rng.integers(0, g.n_labels, g.n_nodes))
    out, rounds = monotone_chains(g, start)
    e = energy_terms(g, out)["total"]
    assert e <= energy_terms(g, start)["total"] + 1e-9 and rounds >= 1
    J = g.n_joints
    for j in range(J):
        nodes = np.arange(g.n_suit) * J + j
        for seq in itertools.product(range(g.n_labels), repeat=g.n_suit):
            trial = out.copy()
            trial[nodes] = seq
            assert energy_terms(g, trial)["total"] >= e - 1e-9


@pytest.mark.parametrize("seed", range(4))
def test_monotone_warp_with_small_shift_has_no_crossings(walk, seed):
    """A ±20 % warp of 131_01 moved 50 mm: 0 crossings, for several noise / dropout draws."""
    w = smooth_warp(len(walk), amplitude=0.2, period=150.0, phase=0.5)
    kim = warp_take(walk, w, noise_mm=2.0, drop=0.1, rng=np.random.default_rng(seed)) + np.array([50.0, 0.0, 0.0])
    corr = match(walk, kim, joints=VISIBLE, fps=RATE)
    assert corr.crossings == 0 and corr.energy.crossing == 0.0
    assert np.median(np.abs(corr.kimono_to_suit - w)) <= 0.5
    assert corr.flag_summary().count == 0


def test_correspondence_round_trip_with_diagnostics(walk, tmp_path):
    w = smooth_warp(len(walk), amplitude=0.2, period=150.0, phase=0.5)
    kim = warp_take(walk, w, noise_mm=2.0, drop=0.1, rng=np.random.default_rng(3))
    corr = match(walk, kim, joints=VISIBLE, fps=RATE, kimono_first_frame=5)
    flags = np.zeros(len(kim), np.uint8)
    flags[10:20] = PLATEAU
    flags[30] = JUMP | LOW_CONFIDENCE
    from dataclasses import replace

    corr = replace(corr, flags=flags, yaw_deg=12.5)
    corr.save(tmp_path / "c.npz")
    back = Correspondence.load(tmp_path / "c.npz")
    assert back.yaw_deg == 12.5 and back.match_fps == pytest.approx(RATE) and back.kimono_fps == pytest.approx(RATE)
    assert np.array_equal(back.flags, flags) and np.allclose(back.confidence, corr.confidence)
    # typed energy and settings round-trip; the NPZ keeps the JSON layout of the dicts they replaced
    assert back.energy == corr.energy and back.params == corr.params and back.params.params == MatchParams.default()
    with np.load(tmp_path / "c.npz") as z:
        e, p = json.loads(str(z["energy"])), json.loads(str(z["params"]))
    assert list(e) == ["data", "continuity", "crossing", "cross_joint", "total", "trws_decoded", "gap"]
    assert e["total"] == corr.energy.total and e["gap"] == pytest.approx(corr.energy.total - corr.lower_bound)
    assert list(p) == [*MatchParams.__dataclass_fields__, "anchors", "reference"]
    assert p["k"] == 64 and p["time_map"] == "dp" and p["anchors"] == [] and p["reference"] is None
    old = Energy.from_dict({k: e[k] for k in ("data", "continuity", "crossing", "cross_joint", "total")})
    assert old.total == e["total"] and math.isnan(old.gap) and old.trws_decoded is None  # a file from before 'gap'
    assert MatchRecord.from_dict({"k": 200, "anchors": [["head", 3, 4]]}) == MatchRecord(
        MatchParams(k=200), (("head", 3, 4),), None)
    s = back.flag_summary().as_dict()
    assert s == {"count": 11, "ranges": [[15, 25], [35, 36]], "by_kind": {"plateau": 10, "jump": 1, "low_confidence": 1,
                                                                   "disagree": 0}}
    line = back.summary_line()
    assert "yaw 12.5 deg" in line and "flagged 11 frames (15:25 35:36)" in line
    assert back.flag_summary().warning() is None and "doubtful" not in line  # 11 of the frames: ranges say it
    mostly = np.full(len(kim), DISAGREE, np.uint8)
    mostly[: len(kim) // 4] = 0
    f = replace(corr, flags=mostly).flag_summary()
    assert f.fraction == pytest.approx(1 - (len(kim) // 4) / len(kim))
    assert f.warning() == (f"the time map is doubtful on {100 * f.fraction:.0f} % of the kimono frames "
                           f"(disagree {f.count}): the two takes may not repeat one act in one order; "
                           "the matched suit pose is a weak prior there")
    assert f.warning() in replace(corr, flags=mostly).summary_line()
    assert back.flagged(np.array([14, 15, 24, 25])).tolist() == [False, True, True, False]
    p = np.array([[100.0, 200.0, 300.0]])
    assert np.allclose(back.to_suit_space(back.to_kimono_space(p)), p)
