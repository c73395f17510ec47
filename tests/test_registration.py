"""Multiple registration: the two-point pose, scoring, survivors, symmetry, the laser case."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from encircle_core.control.geometry import wrap_angle
from encircle_core.errors import ConfigError
from encircle_core.localization import (
    RegistrationParams,
    inverse,
    marker_predictions,
    register,
    relative_pose,
    transform,
    two_point_cov,
    two_point_pose,
)
from encircle_core.sensing import (
    LaserParams,
    MarkerParams,
    PerceptionSet,
    detect,
    scan,
    scene_segments,
)

OFFSET = MarkerParams().offset
SIG_ALONG, SIG_ACROSS = 0.005, 0.01  # synthetic detection noise, along / across the beam


def markers(world: np.ndarray, offset: float = OFFSET) -> np.ndarray:
    """World marker centres of carriers at ``world (N, 3)``."""
    return world[:, :2] + offset * np.stack([np.cos(world[:, 2]), np.sin(world[:, 2])], -1)


def synthetic_detections(world, observer, rng, offset=OFFSET, extra=(), fov=None):
    """Noisy anonymous detections by ``observer`` of every other carrier's marker and of the
    world points ``extra``, in the observer's frame, with their (true) covariances."""
    fov = PerceptionSet() if fov is None else fov
    world = np.asarray(world, dtype=float)
    others = [k for k in range(len(world)) if k != observer]
    pts_w = markers(world[others], offset)
    if len(extra):
        pts_w = np.concatenate([pts_w, np.asarray(extra, dtype=float)])
    p = transform(inverse(world[observer]), pts_w)
    p = p[fov.contains(p)]
    u = p / np.linalg.norm(p, axis=1, keepdims=True)
    v = np.stack([-u[:, 1], u[:, 0]], -1)
    covs = (SIG_ALONG**2 * u[:, :, None] * u[:, None] + SIG_ACROSS**2 * v[:, :, None] * v[:, None])
    noise = (SIG_ALONG * rng.standard_normal(len(p)))[:, None] * u \
        + (SIG_ACROSS * rng.standard_normal(len(p)))[:, None] * v
    perm = rng.permutation(len(p))  # anonymous: the order says nothing
    return (p + noise)[perm], covs[perm]


def pose_error(q, truth):
    return float(np.hypot(*(q[:2] - truth[:2]))), abs(float(wrap_angle(q[2] - truth[2])))


def find(hyps, truth, dist=0.05, ang=0.0524):  # 3 deg
    """Index of the hypothesis matching ``truth``, or None."""
    for k, h in enumerate(hyps):
        d, a = pose_error(h.pose, truth)
        if d < dist and a < ang:
            return k
    return None


def triangle(radius=0.8):
    """Three robots on an equilateral triangle, each facing the centre."""
    ang = np.deg2rad([0.0, 120.0, 240.0])
    return np.stack([radius * np.cos(ang), radius * np.sin(ang), ang + np.pi], -1)


# ----------------------------------------------------------------- two-point solution
@settings(max_examples=200, deadline=None)
@given(x=st.floats(-2, 2), y=st.floats(-2, 2), th=st.floats(-np.pi, np.pi),
       offset=st.floats(-0.1, 0.1))
def test_two_point_pose_round_trips(x, y, th, offset):
    q = np.array([x, y, th])
    z_ij, z_ji = marker_predictions(q, offset)
    if np.hypot(*(z_ij - [offset, 0.0])) < 0.1:  # markers on top of each other
        return
    got = two_point_pose(z_ij, z_ji, offset)
    assert np.allclose(got[:2], q[:2], atol=1e-9)
    assert abs(wrap_angle(got[2] - th)) < 1e-9


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-2, 2), y=st.floats(-2, 2), th=st.floats(-np.pi, np.pi))
def test_register_recovers_a_noise_free_mutual_sighting(x, y, th):
    q = np.array([x, y, th])
    z_ij, z_ji = marker_predictions(q, OFFSET)
    if np.hypot(*(z_ij - [OFFSET, 0.0])) < 0.1:
        return
    c = 1e-4 * np.eye(2)[None]
    hyps = register(z_ij[None], c, z_ji[None], c, RegistrationParams(offset=OFFSET))
    assert len(hyps) == 1 and hyps[0].pair == (0, 0)
    assert np.allclose(hyps[0].pose[:2], q[:2], atol=1e-9)
    assert abs(wrap_angle(hyps[0].pose[2] - th)) < 1e-9
    assert np.all(np.linalg.eigvalsh(hyps[0].cov) > 0)


def test_marker_predictions_match_the_scene_marker_convention(rng):
    world = rng.uniform(-2, 2, (2, 3))
    z_ij, z_ji = marker_predictions(relative_pose(world[0], world[1]), OFFSET)
    c = MarkerParams().centres(world)
    assert np.allclose(z_ij, transform(inverse(world[0]), c[1]))
    assert np.allclose(z_ji, transform(inverse(world[1]), c[0]))


def test_two_point_covariance_matches_monte_carlo(rng):
    truth = np.array([1.1, 0.3, 2.5])
    a0, b0 = marker_predictions(truth, OFFSET)
    ca = np.array([[4e-4, 1e-4], [1e-4, 1e-4]])
    cb = np.diag([1e-4, 3e-4])
    n = 4000
    a = a0 + rng.multivariate_normal(np.zeros(2), ca, n)
    b = b0 + rng.multivariate_normal(np.zeros(2), cb, n)
    q = two_point_pose(a, b, OFFSET)
    err = q - truth
    err[:, 2] = wrap_angle(err[:, 2])
    emp = np.cov(err.T)
    pred = two_point_cov(a0, b0, ca, cb, OFFSET)
    assert np.allclose(np.sqrt(np.diag(emp)), np.sqrt(np.diag(pred)), rtol=0.1)
    assert np.allclose(np.mean(err, axis=0), 0.0, atol=3 * np.sqrt(np.diag(pred) / n) + 1e-4)


# ------------------------------------------------------------------ registration
def test_true_hypothesis_is_best_in_a_generic_scene_with_clutter(rng):
    world = np.array([[0.0, 0.0, 0.2], [1.2, 0.3, 2.9], [0.6, 1.0, -1.7], [0.7, -0.8, 1.0]])
    posts = np.array([[0.9, -0.1], [0.4, 0.5]])
    pi_, ci = synthetic_detections(world, 0, rng, extra=posts)
    pj, cj = synthetic_detections(world, 1, rng, extra=posts)
    hyps = register(pi_, ci, pj, cj, RegistrationParams(offset=OFFSET))
    truth = relative_pose(world[0], world[1])
    k = find(hyps, truth)
    assert k == 0, [h.pose for h in hyps]
    assert hyps[0].score == 4  # two robots and two posts seen by both
    assert all(h.score < hyps[0].score for h in hyps[1:])


def test_symmetric_triangle_keeps_the_ambiguous_hypotheses(rng):
    world = triangle()
    pi_, ci = synthetic_detections(world, 0, rng)
    pj, cj = synthetic_detections(world, 1, rng)
    hyps = register(pi_, ci, pj, cj, RegistrationParams(offset=OFFSET))
    true_j = relative_pose(world[0], world[1])
    as_if_k = relative_pose(world[0], world[2])  # j taken for k: same view, by symmetry
    assert len(hyps) >= 2
    kt, kk = find(hyps, true_j), find(hyps, as_if_k)
    assert kt is not None and kk is not None and kt != kk
    assert hyps[kt].score == hyps[kk].score == 1


def test_two_robots_alone_give_one_hypothesis(rng):
    world = np.array([[0.0, 0.0, 0.0], [1.0, 0.4, 2.8]])
    pi_, ci = synthetic_detections(world, 0, rng)
    pj, cj = synthetic_detections(world, 1, rng)
    hyps = register(pi_, ci, pj, cj, RegistrationParams(offset=OFFSET))
    assert len(hyps) == 1 and hyps[0].score == 0
    d, a = pose_error(hyps[0].pose, relative_pose(world[0], world[1]))
    sd = np.sqrt(np.diag(hyps[0].cov))
    assert d < 4 * np.hypot(*sd[:2]) and a < 4 * sd[2]


def test_pairs_with_different_mutual_distances_are_rejected():
    c = np.eye(2)[None] * 1e-4
    assert register([[1.0, 0.0]], c, [[1.5, 0.0]], c) == []
    assert len(register([[1.0, 0.0]], c, [[0.0, 1.0]], c)) == 1


def test_empty_scans_give_no_hypothesis():
    c = np.eye(2)[None] * 1e-4
    assert register(np.zeros((0, 2)), np.zeros((0, 2, 2)), [[1.0, 0.0]], c) == []


def test_near_duplicate_hypotheses_are_merged(rng):
    world = np.array([[0.0, 0.0, 0.0], [1.0, 0.4, 2.8]])
    pi_, ci = synthetic_detections(world, 0, rng)
    pj, cj = synthetic_detections(world, 1, rng)
    pi2 = np.concatenate([pi_, pi_ + 0.004])  # a double detection of j
    ci2 = np.concatenate([ci, ci])
    hyps = register(pi2, ci2, pj, cj, RegistrationParams(offset=OFFSET))
    assert len(hyps) == 1 and hyps[0].merged == 2
    apart = register(pi2, ci2, pj, cj, RegistrationParams(offset=OFFSET, merge_distance=1e-4,
                                                          merge_angle=1e-5))
    assert len(apart) == 2


def test_registration_is_deterministic_for_a_seed():
    world = triangle()
    runs = []
    for _ in range(2):
        g = np.random.default_rng(7)
        pi_, ci = synthetic_detections(world, 0, g)
        pj, cj = synthetic_detections(world, 1, g)
        runs.append(register(pi_, ci, pj, cj, RegistrationParams(offset=OFFSET)))
    assert len(runs[0]) == len(runs[1])
    for h0, h1 in zip(runs[0], runs[1], strict=True):
        assert np.array_equal(h0.pose, h1.pose) and h0.pair == h1.pair


def test_laser_and_detector_end_to_end(rng):
    """Real ray casting and detector: the true relative pose is the best hypothesis."""
    world = np.array([[0.0, 0.0, 0.1], [1.1, 0.25, np.pi - 0.2], [0.55, 0.9, -1.6]])
    posts = np.array([[0.6, -0.5]])
    scene = scene_segments(world, MarkerParams(), posts=posts)
    laser = LaserParams()
    dets = detect(scan(world, scene, laser, rng), laser)
    assert len(dets[0].points) >= 2 and len(dets[1].points) >= 2
    hyps = register(dets[0].points, dets[0].covs, dets[1].points, dets[1].covs,
                    RegistrationParams(offset=OFFSET))
    truth = relative_pose(world[0], world[1])
    k = find(hyps, truth, dist=0.03, ang=np.deg2rad(3.0))
    assert k == 0, [(h.pose, h.score) for h in hyps]
    assert hyps[0].score >= 1


@pytest.mark.parametrize("kw", [
    {"offset": float("nan")}, {"pair_gate": 0.0}, {"gate": -1.0}, {"min_score": -1},
    {"score_slack": 1.5}, {"merge_distance": 0.0}, {"merge_angle": float("inf")},
    {"cov_floor": (0.1, 0.1)}, {"cov_floor": (0.1, -0.1, 0.1)}, {"min_score": True},
])
def test_bad_parameters_raise_config_error(kw):
    with pytest.raises(ConfigError):
        RegistrationParams(**kw)


def test_malformed_detections_raise_config_error():
    with pytest.raises(ConfigError):
        register([[1.0, 0.0]], np.zeros((2, 2, 2)), [[1.0, 0.0]], np.eye(2)[None])
    with pytest.raises(ConfigError):
        register([[np.nan, 0.0]], np.eye(2)[None], [[1.0, 0.0]], np.eye(2)[None])


def test_compiled_registration_equals_the_reference(rng):
    """The numba kernel returns the reference's hypotheses (pose, covariance, score, pair,
    merge count, order) on random formations with clutter, to round-off."""
    from encircle_core.localization import register_compiled

    prm = RegistrationParams(offset=OFFSET)
    n_hyps = 0
    for _ in range(60):
        n = int(rng.integers(2, 6))
        world = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        extra = rng.uniform(-1.5, 1.5, (int(rng.integers(0, 3)), 2))
        pi_, ci = synthetic_detections(world, 0, rng, extra=extra)
        pj, cj = synthetic_detections(world, 1, rng, extra=extra)
        want = register(pi_, ci, pj, cj, prm)
        got = register_compiled(pi_, ci, pj, cj, prm)
        assert len(got) == len(want)
        for g, w in zip(got, want, strict=True):
            assert (g.score, g.pair, g.merged) == (w.score, w.pair, w.merged)
            assert np.allclose(g.pose, w.pose, rtol=0, atol=1e-9)
            assert np.allclose(g.cov, w.cov, rtol=1e-7, atol=1e-12)
        n_hyps += len(want)
    assert n_hyps > 20


def test_read_only_detections_use_the_compiled_signature_of_writable_ones(rng):
    """A received message's arrays are read-only; the compiled registration must not meet
    them as a new numba signature (compiled at run time in every process that does)."""
    from encircle_core.kernel.localization import register_kernel
    from encircle_core.localization.registration import register_compiled

    pts = rng.uniform(-1, 1, (4, 2))
    covs = np.tile(np.eye(2) * 1e-4, (4, 1, 1))
    register_compiled(pts, covs, pts + 0.1, covs)
    known = len(register_kernel.signatures)
    frozen = [a.copy() for a in (pts, covs, pts + 0.1, covs)]
    for a in frozen:
        a.setflags(write=False)
    register_compiled(*frozen)
    assert len(register_kernel.signatures) == known
