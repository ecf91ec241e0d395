"""Attack suite (issue 15): public functions refuse wrong argument types and absurd values with an
InputError naming the argument (never a raw TypeError, ZeroDivisionError or MemoryError)."""

from __future__ import annotations

import numpy as np
import pytest

from wasou_ik import InputError, Take, load_rig
from wasou_ik.io import load_take


@pytest.fixture(scope="module")
def take() -> Take:
    pos = np.random.default_rng(0).normal(size=(50, 2, 3)) * 100
    return Take(joints=("a", "b"), positions=pos, fps=100.0, source="t")


@pytest.mark.parametrize("call, argument", [
    (lambda t: t.resample(0), "fps"),
    (lambda t: t.resample(1e-300), "fps"),
    (lambda t: t.resample(1e10), "fps"),
    (lambda t: t.resample("x"), "fps"),
    (lambda t: t.crop("a", None), "start"),
    (lambda t: t.crop(0, 2.5), "stop"),
    (lambda t: t.masked(5), "hide"),
    (lambda t: t.masked("a"), "hide"),
    (lambda t: load_take(123), "path"),
    (lambda t: load_take("x.bvh", fps=0), "fps"),
    (lambda t: load_take("x.bvh", unit=3), "unit"),
    (lambda t: load_take("x.bvh", up_axis="w"), "up_axis"),
    (lambda t: load_rig(123), "rig"),
    (lambda t: load_rig("kimono99"), "rig"),
    (lambda t: Take(("a",), np.zeros((3, 1, 3)), fps=1e-300), "fps"),
    (lambda t: Take(("a",), np.full((3, 1, 3), np.inf), fps=100), "positions"),
    (lambda t: Take(("a",), np.full((3, 1, 3), 1e308), fps=100), "positions"),
    (lambda t: Take(("a",), np.zeros((3, 1, 3)), fps=100, first_frame=-1), "first_frame"),
])
def test_public_functions_name_the_argument(take, call, argument):
    with pytest.raises(InputError) as exc:
        call(take)
    assert exc.value.field == argument and "\n" not in str(exc.value)
