"""The matching says when its own diagnostics are weaker: the posture map's fallback reaches the
correspondence, its file, its summary and the run's warnings."""

import warnings

import numpy as np

from matching import Correspondence, match

JOINTS = ("head", "left_wrist", "right_wrist", "left_ankle", "right_ankle")


def _take(n: int, fps: float = 60.0) -> np.ndarray:
    """Five joints walking along x with a 1 Hz swing (mm)."""
    t = np.arange(n) / fps
    base = np.array([[0, 0, 1600], [0, 200, 900], [0, -200, 900], [0, 100, 100], [0, -100, 100]], float)
    x = np.repeat(base[None], n, axis=0)
    x[..., 0] += 800.0 * t[:, None]
    x[:, 1:3, 0] += 250.0 * np.sin(2 * np.pi * t)[:, None] * np.array([1, -1])
    x[:, 3:5, 0] += 200.0 * np.sin(2 * np.pi * t + 1.0)[:, None] * np.array([-1, 1])
    x[:, 3:5, 2] += 60.0 * np.clip(np.sin(2 * np.pi * t)[:, None] * np.array([1, -1]), 0, None)
    return x


def test_a_kimono_take_over_twice_the_suit_take_notes_the_fallback(tmp_path):
    from wasou_ik import steps
    from wasou_ik.rig import load_rig
    from wasou_ik.take import Take

    suit = _take(240)
    kim = np.concatenate([suit, suit[::-1], suit])  # 720 frames: no slope-bounded path exists
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the note is carried, not only warned
        corr = match(suit, kim, joints=JOINTS, fps=60.0, reference="head")
    assert len(corr.notes) == 1 and "unconstrained DTW stands in" in corr.notes[0]
    assert corr.summary()["notes"] == list(corr.notes)
    assert corr.notes[0] in corr.summary_line()
    corr.save(tmp_path / "c.npz")
    assert Correspondence.load(tmp_path / "c.npz").notes == corr.notes
    rig = load_rig("paper25")
    take = Take(joints=JOINTS, positions=suit, fps=60.0)
    lines = steps.run_warnings(rig, take, take, corr)
    assert [w for w in lines if w.startswith("matching: posture map:")] == [f"matching: {corr.notes[0]}"]


def test_a_usual_pair_has_no_note(tmp_path):
    suit = _take(240)
    corr = match(suit, suit[20:220], joints=JOINTS, fps=60.0, reference="head")
    assert corr.notes == ()
    corr.save(tmp_path / "c.npz")
    assert Correspondence.load(tmp_path / "c.npz").notes == ()


def test_the_oracle_of_evaluate_says_when_it_is_weaker(shared_data):
    """A second take more than twice as long as the suit take has no slope-bounded oracle either: the
    whole-body DTW without a slope bound stands in, and ``evaluate`` says so in its warnings and in
    ``match_oracle`` (before, only a Python warning on stderr said it)."""
    from wasou_ik import steps
    from wasou_ik.evaluation.evaluate import evaluate_pair
    from wasou_ik.rig import load_rig

    rig = load_rig()
    suit = steps.load_side(shared_data / "cmu_slowwalk" / "007_04.bvh", rig)
    suit = suit.crop(suit.first_frame, suit.first_frame + 120)  # 2 s against the second take's 258 frames
    second = steps.load_side(shared_data / "cmu_slowwalk" / "007_05.bvh", rig)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # carried, not only warned
        ev = evaluate_pair(suit, second, rig)[0]
    note = ev.match_oracle.note
    assert note.startswith("no path of slope >= 0.5: 257 rows need at least 129 columns, got 119")  # at 59.94 fps
    assert f"match oracle: {note}" in ev.warnings
    assert ev.to_dict()["match_oracle"]["note"] == note
    # the matching's own posture map falls back too, and says so (test above)
    assert any(w.startswith("matching: posture map: no path of slope") for w in ev.warnings)
    full = evaluate_pair(steps.load_side(shared_data / "cmu_slowwalk" / "007_04.bvh", rig), second, rig)[0]
    assert full.match_oracle.note == "" and not any(w.startswith("match oracle") for w in full.warnings)
