"""The one pairwise term of the matching MRF, ``f(Δ) = a1 |Δ - σ| + a2 max(0, -Δ)``."""

from pathlib import Path

import numpy as np

from matching.costs import pair_cost, pair_terms
from matching.distance_transform import brute_force


def test_pair_cost_hand_computed():
    delta = np.array([-2.0, 0.0, 1.0, 3.0])
    # a1 |Δ - 1| = 2 * [3, 1, 0, 2]; a2 max(0, -Δ) = 3 * [2, 0, 0, 0]
    cont, cross = pair_terms(delta, 2.0, 3.0, 1.0)
    np.testing.assert_array_equal(cont, [6.0, 2.0, 0.0, 4.0])
    np.testing.assert_array_equal(cross, [6.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(pair_cost(delta, 2.0, 3.0, 1.0), [12.0, 2.0, 0.0, 4.0])
    # eq. 13 (cross-joint): σ = a2 = 0 gives a1 |Δ|, symmetric in Δ
    np.testing.assert_array_equal(pair_cost(delta, 0.5, 0.0, 0.0), [1.0, 0.0, 0.5, 1.5])


def test_brute_force_message_uses_the_pair_cost():
    xs, ys, h = np.array([0.0, 2.0, 5.0]), np.array([1.0, 4.0]), np.array([0.0, 1.0, 10.0])
    # forward: Δ = y - x; min over x of h(x) + 1 |Δ - 1| + 2 max(0, -Δ)
    # y=1: x=0 -> 0 + 0 = 0 ; y=4: x=2 -> 1 + 1 = 2 (x=0: 0 + 3 = 3)
    np.testing.assert_array_equal(brute_force(xs, ys, h, 1.0, 2.0, 1.0, False), [0.0, 2.0])


def test_no_second_copy_of_the_pairwise_term_in_matching():
    root = Path(__file__).resolve().parents[1] / "matching"
    copies = [p.name for p in root.glob("*.py")
              if p.name != "costs.py" and "maximum(0.0, -" in p.read_text(encoding="utf-8")]
    assert copies == []
