"""The one body frame (matching/body_frame.py) of the pose model and the mirror test, for any up axis."""

import numpy as np

from matching.body_frame import from_body, heading_rotations, horizontal_axes, to_body


def _pose(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    head = rng.normal(0, 800, (n, 3))
    left = head[:, None, :] + rng.normal(0, 300, (n, 2, 3))
    right = head[:, None, :] + rng.normal(0, 300, (n, 2, 3))
    pts = head[:, None, :] + rng.normal(0, 600, (n, 5, 3))
    return head, left, right, pts


def test_every_up_axis_sees_the_same_body_coordinates():
    """A take with Y up (or X up) is the Z-up take turned by the cyclic relabelling of the axes: its body
    coordinates (to the left, forward, up) are the same, and they round-trip."""
    rng = np.random.default_rng(3)
    head, left, right, pts = _pose(rng, 50)
    ref = to_body(pts, head, heading_rotations(head, left, right, up=2))
    for up, idx in ((1, [1, 2, 0]), (0, [2, 0, 1])):  # new = old[idx]: old z on axis `up`, old x, y on its horizontals
        a, b = horizontal_axes(up)
        assert (idx[a], idx[b], idx[up]) == (0, 1, 2)
        h, l, r, p = (x[..., idx] for x in (head, left, right, pts))
        rot = heading_rotations(h, l, r, up=up)
        np.testing.assert_allclose(to_body(p, h, rot), ref, atol=1e-9)
        np.testing.assert_allclose(from_body(to_body(p, h, rot), h, rot), p, atol=1e-9)
        np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)  # proper rotations


def test_a_vertical_left_right_vector_has_no_heading():
    head = np.zeros((2, 3))
    left = np.array([[[0.0, 0.0, 500.0]], [[100.0, 0.0, 0.0]]])
    right = np.zeros((2, 1, 3))
    rot = heading_rotations(head, left, right)
    assert np.isnan(rot[0]).all() and np.isfinite(rot[1]).all()
    np.testing.assert_allclose(rot[1][:, 0], [1.0, 0.0, 0.0])  # x̂ to the left, along the pair
