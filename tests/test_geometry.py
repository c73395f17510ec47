"""Angles and target-centred polar coordinates (Fig. 2, heading identity)."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from encircle_core.control.geometry import polar_of_pose, pose_of_polar, wrap_2pi, wrap_angle

finite = st.floats(-50, 50, allow_nan=False)


@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=1, max_size=20))
def test_wrap_ranges_and_congruence(a):
    a = np.array(a)
    w, w2 = wrap_angle(a), wrap_2pi(a)
    assert np.all((w > -np.pi) & (w <= np.pi))
    assert np.all((w2 >= 0) & (w2 < 2 * np.pi))
    assert np.allclose(np.exp(1j * w), np.exp(1j * a), atol=1e-9)
    assert np.allclose(np.exp(1j * w2), np.exp(1j * a), atol=1e-9)


def test_wrap_boundaries():
    assert wrap_angle(-np.pi) == np.pi
    assert wrap_angle(np.pi) == np.pi
    assert wrap_2pi(2 * np.pi) == 0.0


@given(finite, finite, st.floats(-4, 4), finite, finite)
def test_polar_round_trip_and_heading_identity(x, y, th, cx, cy):
    pose = np.array([x, y, th])
    target = np.array([cx, cy])
    if np.hypot(x - cx, y - cy) < 1e-6:
        return
    rho, gamma, phi = polar_of_pose(pose, target)
    assert np.isclose(rho, np.hypot(x - cx, y - cy))
    # theta = phi + pi - gamma (Fig. 2)
    assert np.isclose(np.exp(1j * th), np.exp(1j * (phi + np.pi - gamma)))
    # gamma is the angle from the forward axis to the line towards the target
    to_target = np.arctan2(cy - y, cx - x)
    assert np.isclose(np.exp(1j * gamma), np.exp(1j * (to_target - th)))
    back = pose_of_polar([rho, gamma, phi], target)
    assert np.allclose(back[:2], pose[:2], atol=1e-9)
    assert np.isclose(np.exp(1j * back[2]), np.exp(1j * th))


def test_polar_of_pose_keeps_the_leading_shape_and_the_numbers_of_its_formula():
    rng = np.random.default_rng(11)
    pose = rng.normal(scale=2.0, size=(2, 4, 3))
    target = rng.normal(size=(4, 2))
    out = polar_of_pose(pose, target)
    d = pose[..., :2] - target
    phi = np.arctan2(d[..., 1], d[..., 0])
    expected = np.stack([np.hypot(d[..., 0], d[..., 1]),
                         wrap_angle(phi + np.pi - pose[..., 2]), phi], axis=-1)
    np.testing.assert_array_equal(out, expected)
    assert polar_of_pose(pose[0, 0]).shape == (3,)
    np.testing.assert_array_equal(polar_of_pose(pose[0, 0]), polar_of_pose(pose[:1, 0])[0])
