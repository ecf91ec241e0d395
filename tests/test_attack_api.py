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


def test_reconstruct_refuses_wrong_types_and_a_correspondence_at_another_rate(take):
    import matching

    from wasou_ik.steps import reconstruct

    rng = np.random.default_rng(1)
    s = rng.normal(size=(40, 2)).cumsum(axis=0)
    corr = matching.match(np.stack([s, s, s], -1).transpose(0, 1, 2)[:, :, :3] * 10, np.stack([s, s, s], -1) * 10,
                          joints=("a", "b"), fps=100.0, solver="dp")
    with pytest.raises(InputError) as exc:
        reconstruct("suit.bvh", take, corr)
    assert exc.value.field == "suit"
    with pytest.raises(InputError) as exc:
        reconstruct(take, take, {"labels": []})
    assert exc.value.field == "correspondence"
    slow = Take(("a", "b"), take.positions, fps=50.0, source="k")
    with pytest.raises(InputError, match="built for a kimono take at 100 fps; the kimono take is at 50 fps"):
        reconstruct(take, slow, corr)
    with pytest.raises(InputError) as exc:
        reconstruct(take, take, corr, d_mm=float("nan"))
    assert exc.value.field == "d_mm"


def test_evaluate_without_the_hidden_truth_refused(shared_data):
    from wasou_ik import evaluate
    from wasou_ik.io import load_take as read

    rig = load_rig("paper25")
    suit = read(shared_data / "cmu_131" / "131_01.bvh", rig=rig)
    second = read(shared_data / "cmu_131" / "131_02.bvh", rig=rig).masked(list(rig.hidden))
    with pytest.raises(InputError, match=r"131_02\.bvh: joints: the hidden joints hip, .* have no sample"):
        evaluate(suit, second, rig)
