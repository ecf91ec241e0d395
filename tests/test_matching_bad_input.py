"""Bad input: one clear line naming source, field and problem; non-zero exit; nothing written."""

import subprocess
import sys

import numpy as np
import pytest

from matching import MatchingInputError, MatchParams, match

J = ("head", "right_wrist")


def walk(n=40, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n)[:, None]
    base = np.concatenate([np.sin(t / 7.0) * 300, np.cos(t / 5.0) * 200, t * 10.0], axis=1)
    return np.stack([base, base + 400], axis=1) + rng.normal(0, 1, (n, 2, 3))


def test_no_visible_joint_in_common():
    with pytest.raises(MatchingInputError, match=r"^joints: joints: no visible joint in common"):
        match(np.zeros((10, 0, 3)), np.zeros((10, 0, 3)), joints=(), fps=60)


def test_all_samples_of_a_joint_missing():
    k = walk()
    k[:, 1] = np.nan
    with pytest.raises(MatchingInputError, match=r"^kimono: joints.right_wrist: every sample of this joint is missing"):
        match(walk(), k, joints=J, fps=60)


@pytest.mark.parametrize("field,value", [("w_o", -1.0), ("w_d", -0.5), ("w_c1", float("nan"))])
def test_negative_weight(field, value):
    with pytest.raises(MatchingInputError, match=rf"^params: {field}: weight must be a finite number >= 0"):
        match(walk(), walk(seed=1), joints=J, fps=60, params=MatchParams(**{field: value}))


def test_k_below_one():
    with pytest.raises(MatchingInputError, match=r"^params: k: need at least 1 candidate per node, got 0"):
        MatchParams.default().with_(k=0)


def test_anchor_outside_the_take():
    from matching import Anchor

    with pytest.raises(MatchingInputError, match=r"anchors\[0\].kimono_frame: 99 is outside the kimono frames 0:40"):
        match(walk(), walk(seed=1), joints=J, fps=60, anchors=[Anchor("head", 3, 99)])


def test_matching_error_is_a_value_error():
    assert issubclass(MatchingInputError, ValueError)


# ---------------------------------------------------------------- command line
def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "wasou_ik", "match", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd)


@pytest.fixture()
def takes(tmp_path):
    from wasou_ik.io import save_take
    from wasou_ik.take import Take

    s = save_take(Take(J, walk(40), 60.0, first_frame=0), tmp_path / "suit.npz")
    k = save_take(Take(J, walk(40, seed=1), 60.0, first_frame=0), tmp_path / "kimono.npz")
    other = save_take(Take(("hip", "neck"), walk(40, seed=2), 60.0), tmp_path / "other.npz")
    return s, k, other


def test_cli_take_shorter_than_the_crop(takes, tmp_path):
    s, k, _ = takes
    out = tmp_path / "out"
    r = cli(s, k, "--suit-frames", "0:500", "--out", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "suit.npz: frames: range 0:500 is outside the take's frames 0:40" in lines[0]
    assert not out.exists()


def test_cli_no_visible_joint_in_common(takes, tmp_path):
    s, _, other = takes
    out = tmp_path / "out"
    r = cli(s, other, "--out", out)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "no visible joint" in r.stderr
    assert not out.exists()


def test_cli_bad_crop_syntax(takes, tmp_path):
    s, k, _ = takes
    r = cli(s, k, "--kimono-frames", "ten:20", "--out", tmp_path / "o")
    assert r.returncode == 2 and "--kimono-frames: expected A:B" in r.stderr
