"""The indentation detector: hits, misses, false positives and calibration."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.sensing import (
    DetectorParams,
    LaserParams,
    MarkerParams,
    add_noise,
    box_walls,
    detect,
    marker_trials,
    nees_test,
    rate_by_bin,
    scene_segments,
    true_ranges,
)

LASER = LaserParams()
QUIET = LaserParams(range_sigma=1e-4, dropout_prob=0.0)
OBS = np.array([[0.0, 0.0, 0.0]])


def _carrier(centre, psi=0.0):
    """Pose of a carrier whose marker centre is at ``centre``, seen at viewing angle psi."""
    m = MarkerParams()
    c = np.asarray(centre, dtype=float)
    heading = np.arctan2(c[1], c[0]) + np.pi + psi - m.yaw
    return [*(c - m.offset * np.array([np.cos(heading), np.sin(heading)])), heading]


def _detect(carriers, rng, laser=LASER, **scene_kw):
    scene = scene_segments(np.vstack([OBS, np.atleast_2d(carriers)]), **scene_kw) \
        if len(carriers) else scene_segments(OBS, **scene_kw)
    ranges = add_noise(true_ranges(OBS, scene, laser), laser, rng)
    return detect(ranges, laser)[0]


def test_face_on_marker_is_detected_accurately(rng):
    det = _detect([_carrier([1.0, 0.3])], rng)
    assert det.points.shape == (1, 2) and det.covs.shape == (1, 2, 2)
    assert np.hypot(*(det.points[0] - [1.0, 0.3])) < 0.01
    c = det.covs[0]
    assert np.allclose(c, c.T) and np.all(np.linalg.eigvalsh(c) > 0)


def test_detections_are_anonymous_robots_target_and_posts_alike(rng):
    centres = np.array([[1.0, 0.0], [0.0, 1.2], [-0.3, -1.0]])
    det = _detect([_carrier(c) for c in centres], rng, posts=[[1.2, 1.0]], post_side=0.08)
    assert det.points.shape == (4, 2)  # three markers and one marker-size post
    assert isinstance(det, tuple) and len(det) == 2  # points and covs only: no ids
    truth = np.vstack([centres, [[1.2, 1.0]]])
    d = np.hypot(*(det.points[:, None, :] - truth[None]).transpose(2, 0, 1))
    assert np.all(d.min(axis=0) < 0.05)  # the post is found about its centre


def test_walls_and_big_objects_are_not_detected(rng):
    det = _detect([], rng, walls=box_walls(-1.5, -1.5, 1.5, 1.5), posts=[[0.8, 0.0]],
                  post_side=0.4)
    assert det.points.shape[0] == 0


@pytest.mark.parametrize(("centre", "psi"), [
    ([1.0, 0.0], np.pi / 2),         # edge-on
    ([2.3, 0.0], 0.0),               # beyond max range
    ([-1.0, 0.1], 0.0),              # in the blind zone
])
def test_misses(centre, psi, rng):
    assert _detect([_carrier(centre, psi)], rng).points.shape[0] == 0


def test_occluded_markers_are_missed(rng):
    hidden = _carrier([1.5, 0.0])
    det = _detect([hidden], rng, posts=[[0.7, 0.0]], post_side=0.2)
    assert det.points.shape[0] == 0  # fully behind a 0.2 m post
    half = _carrier([1.5, 0.06])
    det = _detect([half], rng, posts=[[0.7, -0.05]], post_side=0.1)
    assert not np.any(np.hypot(*(det.points - [1.5, 0.06]).T) < 0.05)  # half hidden


def test_marker_close_to_a_wall_is_missed_far_from_it_found(rng):
    walls = np.array([[[1.2, -2.0], [1.2, 2.0]]])
    close = _detect([_carrier([1.18, 0.0])], rng, walls=walls)
    far = _detect([_carrier([0.7, 0.0])], rng, walls=walls)
    assert close.points.shape[0] == 0 and far.points.shape[0] == 1


def test_scan_edges_and_rows_do_not_mix(rng):
    """Two robots' scans in one call give each robot only its own detections."""
    poses = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
    carriers = np.vstack([poses, [_carrier([1.0, 0.0])]])
    scene = scene_segments(carriers)
    dets = detect(add_noise(true_ranges(poses, scene, LASER), LASER, rng), LASER)
    assert dets[0].points.shape == (1, 2) and dets[1].points.shape == (0, 2)


def test_probability_of_detection_vs_range_and_viewing_angle(rng):
    n = 600
    rho = rng.uniform(0.2, 2.2, n)
    psi = rng.uniform(0.0, np.pi / 2, n)
    res = marker_trials(rho, psi, rng.uniform(-1.8, 1.8, n), rng)
    pd_r, _ = rate_by_bin(rho, res.detected, [0.2, 1.0, 1.8, 2.05, 2.2])
    inner = rho < 1.8
    pd_a, _ = rate_by_bin(psi[inner], res.detected[inner], np.deg2rad([0, 60, 84, 90]))
    assert pd_r[0] > 0.85 and pd_r[1] > 0.8 and pd_r[3] == 0.0
    assert pd_a[0] > 0.95 and pd_a[2] < 0.3
    assert res.n_false.sum() == 0  # a lone marker causes no clutter


def test_covariance_is_calibrated_nees_within_chi_square_bounds():
    rng = np.random.default_rng(2024)
    n = 2500
    res = marker_trials(rng.uniform(0.1, 2.0, n), rng.uniform(-1.396, 1.396, n),
                        rng.uniform(-2.05, 2.05, n), rng)
    out = nees_test(res.errors, res.covs)
    assert out.n > 0.8 * n
    assert out.passed, out


def test_nees_test_detects_a_wrong_covariance(rng):
    cov = np.array([[4e-6, 1e-6], [1e-6, 1e-5]])
    e = rng.multivariate_normal([0, 0], cov, size=3000)
    covs = np.broadcast_to(cov, (3000, 2, 2))
    assert nees_test(e, covs).passed
    assert not nees_test(e, 0.7 * covs).passed and not nees_test(e, 1.4 * covs).passed


@pytest.mark.parametrize("kw", [{"jump": 0.0}, {"min_width": 0.5}, {"min_points": 0},
                                {"max_incidence": 2.0}, {"cov_floor": -1.0}])
def test_bad_parameters(kw):
    with pytest.raises(ConfigError, match=f"DetectorParams.{next(iter(kw))}"):
        DetectorParams(**kw)


def test_compiled_scan_and_detector_equal_the_references():
    """sensing.compiled: ranges, hit indices and detections of random formations equal the
    numpy references' to round-off (no beam hits in one and misses in the other)."""
    from encircle_core.sensing.compiled import cast_rays_compiled, detect_compiled
    from encircle_core.sensing.raycast import cast_rays

    g = np.random.default_rng(1)
    laser = LaserParams()
    n_det = 0
    for _ in range(80):
        n = int(g.integers(2, 6))
        world = np.column_stack([g.uniform(-1, 1, (n, 2)), g.uniform(-np.pi, np.pi, n)])
        sc = scene_segments(world, MarkerParams(), walls=box_walls(-2, -2, 2, 2))
        args = (world[:, :2], world[:, 2], laser.beam_angles, sc.segments, laser.max_range)
        kw = {"owner": sc.owner, "exclude": np.arange(n), "return_index": True}
        ra, ia = cast_rays(*args, **kw)
        rb, ib = cast_rays_compiled(*args, **kw)
        assert np.array_equal(np.isfinite(ra), np.isfinite(rb)) and np.array_equal(ia, ib)
        assert np.allclose(ra, rb, rtol=0, atol=1e-12)
        r = add_noise(ra, laser, g)
        for x, y in zip(detect(r, laser), detect_compiled(r, laser), strict=True):
            assert len(x.points) == len(y.points)
            assert np.allclose(x.points, y.points, rtol=0, atol=1e-12)
            assert np.allclose(x.covs, y.covs, rtol=1e-9, atol=1e-15)
            n_det += len(x.points)
    assert n_det > 100
