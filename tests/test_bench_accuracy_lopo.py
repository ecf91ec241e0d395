"""bench_accuracy.py's leave-one-pair-out choice: each pair's setting comes from the other pairs only."""

import importlib.util
import sys
from pathlib import Path

import numpy as np

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _bench():
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location("bench_accuracy", SCRIPTS / "bench_accuracy.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules["bench_accuracy"] = mod  # its dataclasses look their module up
        spec.loader.exec_module(mod)
        return mod
    finally:
        sys.path.remove(str(SCRIPTS))


def test_held_out_choice_never_looks_at_the_held_pair():
    bench = _bench()
    # per pair, the error of each candidate: pair "a" alone would pick 1, the others all pick 3
    err = {"a": {1: 0.1, 2: 0.5, 3: 0.9}, "b": {1: 0.9, 2: 0.5, 3: 0.2},
           "c": {1: 0.8, 2: 0.5, 3: 0.3}, "d": {1: 0.6, 2: 0.4, 3: 0.35}}

    def mean_score(pool, c):
        return float(np.mean([err[n][c] for n in pool]))

    held = bench.held_out(list(err), (1, 2, 3), mean_score)
    assert held == {"a": 3, "b": 2, "c": 2, "d": 3}
    # the worst-pair criterion (the κ choice): the smallest largest error over the other pairs
    held_max = bench.held_out(list(err), (1, 2, 3), lambda pool, c: max(err[n][c] for n in pool))
    assert held_max == {"a": 3, "b": 2, "c": 2, "d": 2}
    # a single pair falls back to itself
    assert bench.held_out(["a"], (1, 2, 3), mean_score) == {"a": 1}


def test_held_out_kappa_is_chosen_at_the_held_pairs_tau():
    bench = _bench()
    # coverage(pair, τ, κ): at τ 3 κ 0.3 suits "b" and "c"; at τ 4 the IK leans on the matched pose
    # and κ 0.5 is needed; "a" (held-out τ 4) must get the τ-4 choice from b and c only
    cov = {(3, 0.3): 0.92, (3, 0.5): 0.99, (4, 0.3): 0.80, (4, 0.5): 0.91}
    held = bench.held_out_kappa(["a", "b", "c"], {"a": 4, "b": 3, "c": 3}, (0.3, 0.5),
                                lambda n, t, k: 0.0 if n == "a" else cov[(t, k)])
    assert held == {"a": 0.5, "b": 0.3, "c": 0.3}
