"""The URG-04LX-class laser model: beams, noise, limits, dropouts, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.sensing import LaserParams, add_noise, scan, scene_segments, true_ranges


def test_default_beam_layout():
    laser = LaserParams()
    a = laser.beam_angles
    assert a.shape == (683,)
    assert np.isclose(np.rad2deg(laser.resolution), 0.352, atol=5e-4)
    np.testing.assert_allclose(np.diff(a), laser.resolution)
    assert np.isclose(a[0], -np.deg2rad(120)) and np.isclose(a[-1], np.deg2rad(120))
    assert laser.period == 0.1 and laser.max_range == 2.0 and laser.min_range == 0.02


def test_noise_statistics_and_limits(rng):
    laser = LaserParams(range_sigma=0.01, dropout_prob=0.05)
    true = np.full((20, 2000), 1.0)
    meas = add_noise(true, laser, rng)
    drop = np.isnan(meas)
    assert abs(drop.mean() - 0.05) < 0.005
    err = meas[~drop] - 1.0
    assert abs(err.mean()) < 5e-4 and abs(err.std() - 0.01) < 5e-4
    edge = add_noise(np.array([[np.inf, 1.999, 0.021, 2.5]]),
                     LaserParams(range_sigma=0.01, dropout_prob=0.0), rng)
    assert np.isinf(edge[0, 0]) and np.isinf(edge[0, 3])
    assert np.isinf(edge[0, 1]) or edge[0, 1] <= 2.0  # the limit applies to the reading
    assert np.isnan(edge[0, 2]) or edge[0, 2] >= 0.02


def test_relative_noise_grows_with_range(rng):
    laser = LaserParams(range_sigma=0.0, range_sigma_rel=0.01, dropout_prob=0.0,
                        max_range=10.0)
    meas = add_noise(np.full((1, 50000), 5.0), laser, rng)
    assert abs(np.std(meas) - 0.05) < 0.002


def test_scan_is_deterministic_given_the_generator():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, np.pi], [0.0, 1.0, -1.0]])
    scene = scene_segments(poses)
    laser = LaserParams()
    s1 = scan(poses, scene, laser, np.random.default_rng(7))
    s2 = scan(poses, scene, laser, np.random.default_rng(7))
    s3 = scan(poses, scene, laser, np.random.default_rng(8))
    np.testing.assert_array_equal(s1, s2)
    assert not np.array_equal(np.nan_to_num(s1), np.nan_to_num(s3))


def test_robot_sees_the_other_robot_marker_not_its_own():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])  # robot 1 ahead, facing away
    laser = LaserParams()
    scene = scene_segments(poses)
    r, idx = true_ranges(poses, scene, laser, return_index=True)
    centre = np.argmin(np.abs(laser.beam_angles))
    assert np.isclose(r[0, centre], 1.0 - 0.05 - 0.0015)  # front face of robot 1's marker
    assert scene.owner[idx[0, centre]] == 1
    assert np.all(np.isinf(r[1]))  # robot 1 sees nothing: robot 0 is behind it


@pytest.mark.parametrize("kw", [{"n_beams": 1}, {"fov": 7.0}, {"max_range": 0.01},
                                {"range_sigma": -1.0}, {"dropout_prob": 1.0},
                                {"rate_hz": 0.0}])
def test_bad_parameters(kw):
    with pytest.raises(ConfigError, match=f"LaserParams\\..*{next(iter(kw))}"):
        LaserParams(**kw)


@pytest.mark.parametrize("kw", [{}, {"range_sigma_rel": 0.01, "dropout_prob": 0.2},
                                {"min_range": 0.5, "dropout_prob": 0.0}])
def test_the_compiled_sensor_model_is_add_noise(kw):
    # the same draws in the same order and the same numbers, bit for bit (inf, nan kept)
    from encircle_core.sensing.compiled import add_noise_compiled

    params = LaserParams(**kw)
    true = np.random.default_rng(4).uniform(0.0, 2.5, (5, params.n_beams))
    true[:, ::7] = np.inf
    a, b = np.random.default_rng(9), np.random.default_rng(9)
    want, got = add_noise(true, params, a), add_noise_compiled(true, params, b)
    assert np.array_equal(want, got, equal_nan=True)
    assert np.isnan(got).any() and np.isinf(got).any()
    assert a.random() == b.random()  # the generators stand at the same state


@pytest.mark.parametrize("carriers", [3, 5, 20])
def test_the_compiled_marker_scan_is_the_scan_of_the_marker_scene(carriers):
    # scene, cast and noise compiled against scene_segments, scan_compiled; 20 carriers
    # take the many-marker route of scene_segments
    from encircle_core.sensing import MarkerParams
    from encircle_core.sensing.compiled import marker_scan_compiled, scan_compiled

    params, marker = LaserParams(), MarkerParams()
    pose_rng = np.random.default_rng(carriers)
    markers = np.column_stack([pose_rng.uniform(-1.5, 1.5, (carriers, 2)),
                               pose_rng.uniform(-np.pi, np.pi, carriers)])
    scanners = markers[:carriers - 1]  # the last carrier is silent
    a, b = np.random.default_rng(2), np.random.default_rng(2)
    want = scan_compiled(scanners, scene_segments(markers, marker), params, a)
    got = marker_scan_compiled(scanners, markers, marker, params, b)
    assert np.array_equal(want, got, equal_nan=True)
    assert np.isfinite(got).sum() > 10  # markers were seen
    with pytest.raises(ConfigError, match="finite"):
        marker_scan_compiled(scanners, np.full((2, 3), np.nan), marker, params, b)
