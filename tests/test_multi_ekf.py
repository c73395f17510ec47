"""Multi-hypothesis EKF: prediction, vectorization, convergence, disambiguation, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from encircle_core.control.geometry import wrap_angle
from encircle_core.errors import ConfigError
from encircle_core.localization import (
    MultiEKF,
    MultiEKFParams,
    RegistrationParams,
    compose,
    inverse,
    marker_predictions,
    odometry_cov,
    register,
    register_detections,
    relative_pose,
    transform,
)
from encircle_core.localization.se2 import compose_jacobians, inverse_jacobian
from encircle_core.sensing import (
    LaserParams,
    MarkerParams,
    PerceptionSet,
    detect,
    scan,
    scene_segments,
)

OFFSET = MarkerParams().offset
SIG_ALONG, SIG_ACROSS = 0.005, 0.01
DT = 0.1
PARAMS = MultiEKFParams(offset=OFFSET)


def markers(world):
    return world[:, :2] + OFFSET * np.stack([np.cos(world[:, 2]), np.sin(world[:, 2])], -1)


FOV = PerceptionSet()


def synthetic_detections(world, observer, rng, fov=FOV):
    """Noisy anonymous detections of the other carriers' markers by ``observer``."""
    others = [k for k in range(len(world)) if k != observer]
    p = transform(inverse(world[observer]), markers(world[others]))
    p = p[fov.contains(p)]
    u = p / np.linalg.norm(p, axis=1, keepdims=True)
    v = np.stack([-u[:, 1], u[:, 0]], -1)
    covs = SIG_ALONG**2 * u[:, :, None] * u[:, None] + SIG_ACROSS**2 * v[:, :, None] * v[:, None]
    noise = (SIG_ALONG * rng.standard_normal(len(p)))[:, None] * u \
        + (SIG_ACROSS * rng.standard_normal(len(p)))[:, None] * v
    perm = rng.permutation(len(p))
    return (p + noise)[perm], covs[perm]


def triangle(radius=0.8):
    ang = np.deg2rad([0.0, 120.0, 240.0])
    return np.stack([radius * np.cos(ang), radius * np.sin(ang), ang + np.pi], -1)


def unicycle_step(world, v, w):
    th = world[:, 2] + w * DT
    return np.stack([world[:, 0] + v * DT * np.cos(world[:, 2] + 0.5 * w * DT),
                     world[:, 1] + v * DT * np.sin(world[:, 2] + 0.5 * w * DT), th], -1)


def run(world, v, w, steps, rng, ekf, params=PARAMS, noisy_odometry=True):
    """Move the carriers, feed robot 0's and 1's odometry and detections to ``ekf``.

    Returns the (position, heading) errors of the dominant hypothesis and its weight per step.
    """
    out = []
    for _ in range(steps):
        new = unicycle_step(world, v, w)
        u = [relative_pose(world[r], new[r]) for r in (0, 1)]
        if noisy_odometry:
            u = [ur + rng.multivariate_normal(np.zeros(3), odometry_cov(ur, params)) for ur in u]
        world = new
        ekf.predict(u[0], u[1])
        pi_, ci = synthetic_detections(world, 0, rng)
        pj, cj = synthetic_detections(world, 1, rng)
        ekf.update(pi_, ci, pj, cj)
        q, _, wt = ekf.dominant()
        truth = relative_pose(world[0], world[1])
        out.append((np.hypot(*(q[:2] - truth[:2])), abs(wrap_angle(q[2] - truth[2])), wt))
    return np.array(out), world


# --------------------------------------------------------------------- SE(2) and prediction
@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=6, max_size=6))
def test_se2_jacobians_match_finite_differences(v):
    a, b = np.array(v[:3]), np.array(v[3:])
    ja, jb = compose_jacobians(a, b)
    jinv = inverse_jacobian(a)
    h = 1e-6
    for k in range(3):
        d = np.zeros(3)
        d[k] = h
        for jac, f, x in ((ja, lambda x: compose(x, b), a), (jb, lambda x: compose(a, x), b),
                          (jinv, inverse, a)):
            num = f(x + d) - f(x - d)
            num[2] = wrap_angle(num[2])
            assert np.allclose(num / (2 * h), jac[:, k], atol=1e-5)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=6, max_size=6))
def test_se2_group_identities(v):
    a, b = np.array(v[:3]), np.array(v[3:])
    assert np.allclose(compose(a, inverse(a)), 0.0, atol=1e-12)
    ab_inv = inverse(compose(a, b))
    ref = compose(inverse(b), inverse(a))
    assert np.allclose(ab_inv[:2], ref[:2], atol=1e-12)
    assert abs(wrap_angle(ab_inv[2] - ref[2])) < 1e-12
    p = np.array([0.3, -0.7])
    assert np.allclose(transform(compose(a, b), p), transform(a, transform(b, p)))


def test_noise_free_prediction_tracks_the_true_relative_pose(rng):
    world = np.array([[0.0, 0.0, 0.3], [1.0, 0.5, -2.0]])
    ekf = MultiEKF(relative_pose(world[0], world[1])[None], 1e-4 * np.eye(3)[None],
                   params=PARAMS)
    for _ in range(50):
        new = unicycle_step(world, np.array([0.2, 0.1]), np.array([0.5, -0.3]))
        ekf.predict(relative_pose(world[0], new[0]), relative_pose(world[1], new[1]))
        world = new
    truth = relative_pose(world[0], world[1])
    assert np.allclose(ekf.x[0, :2], truth[:2], atol=1e-12)
    assert abs(wrap_angle(ekf.x[0, 2] - truth[2])) < 1e-12
    assert np.all(np.diff(np.linalg.eigvalsh(ekf.P[0])) >= 0) and ekf.P[0, 2, 2] > 1e-4


def test_bank_equals_independent_filters(rng):
    """The vectorized bank gives each hypothesis exactly what a lone filter would."""
    world = np.array([[0.0, 0.0, 0.1], [1.1, 0.3, 2.9], [0.5, 1.0, -1.5]])
    x0 = relative_pose(world[0], world[1]) + np.array([[0.0, 0.0, 0.0], [0.03, -0.02, 0.04],
                                                      [-0.04, 0.03, -0.05]])
    p0 = np.tile(np.diag([4e-3, 4e-3, 4e-3]), (3, 1, 1))
    prm = MultiEKFParams(offset=OFFSET, prune_weight=0.0, merge_distance=1e-9,
                         merge_angle=1e-9)
    bank = MultiEKF(x0, p0, params=prm)
    lone = [MultiEKF(x0[k:k + 1], p0[k:k + 1], params=prm) for k in range(3)]
    v, w = np.array([0.1, 0.1, 0.0]), np.array([0.2, -0.2, 0.0])
    for _ in range(10):
        new = unicycle_step(world, v, w)
        u0, u1 = relative_pose(world[0], new[0]), relative_pose(world[1], new[1])
        world = new
        dets = synthetic_detections(world, 0, rng) + synthetic_detections(world, 1, rng)
        ll = bank.predict(u0, u1) or bank.update(*dets)
        for k, f in enumerate(lone):
            f.predict(u0, u1)
            assert np.isclose(f.update(*dets)[0], ll[k])
    for k, f in enumerate(lone):
        assert np.allclose(bank.x[k], f.x[0]) and np.allclose(bank.P[k], f.P[0])


# ------------------------------------------------------------------------- convergence
def test_converges_from_an_offset_initial_guess(rng):
    world = np.array([[0.0, 0.0, 0.0], [1.2, 0.2, np.pi], [0.4, -0.9, 1.0]])
    truth = relative_pose(world[0], world[1])
    ekf = MultiEKF((truth + [0.1, -0.08, 0.08])[None], np.diag([0.01, 0.01, 0.01])[None],
                   params=PARAMS)
    err, world = run(world, np.array([0.1, 0.08, 0.0]), np.array([0.15, -0.1, 0.0]), 40, rng,
                     ekf)
    assert np.all(err[-10:, 0] < 0.03) and np.all(err[-10:, 1] < np.deg2rad(3.0))


@pytest.mark.slow
def test_covariance_is_consistent_mean_nees_near_three():
    """Mean NEES of the tracked pose over seeds and steps is about dim = 3."""
    nees = []
    for seed in range(8):
        g = np.random.default_rng(seed)
        world = np.array([[0.0, 0.0, 0.0], [1.2, 0.2, np.pi], [0.4, -0.9, 1.0]])
        truth = relative_pose(world[0], world[1])
        ekf = MultiEKF((truth + [0.1, -0.08, 0.08])[None], np.diag([0.01, 0.01, 0.01])[None],
                       params=PARAMS)
        for k in range(30):
            _, world = run(world, np.array([0.1, 0.08, 0.0]), np.array([0.15, -0.1, 0.0]), 1,
                           g, ekf)
            q, p, _ = ekf.dominant()
            e = q - relative_pose(world[0], world[1])
            e[2] = wrap_angle(e[2])
            if k >= 10:
                nees.append(e @ np.linalg.solve(p, e))
    assert 2.0 < np.mean(nees) < 4.5, np.mean(nees)


def test_symmetric_start_is_disambiguated_by_motion(rng):
    """The triangle leaves two registrations; motion lets the true one dominate."""
    world = triangle()
    pi_, ci = synthetic_detections(world, 0, rng)
    pj, cj = synthetic_detections(world, 1, rng)
    hyps = register(pi_, ci, pj, cj, RegistrationParams(offset=OFFSET))
    assert len(hyps) >= 2
    ekf = MultiEKF.from_hypotheses(hyps, PARAMS)
    assert len(ekf) >= 2 and np.allclose(ekf.weights, 1 / len(ekf))
    v, w = np.array([0.08, 0.05, 0.1]), np.array([0.2, -0.15, 0.05])
    err, world = run(world, v, w, 40, rng, ekf)
    assert err[-1, 0] < 0.03 and err[-1, 1] < np.deg2rad(3.0)
    assert err[-1, 2] > 0.99
    assert np.all(err[-10:, 0] < 0.03) and np.all(err[-10:, 1] < np.deg2rad(3.0))
    first = int(np.argmax(err[:, 2] > 0.9))
    assert first < 30  # the true hypothesis takes over within a few tens of steps


def test_laser_and_detector_end_to_end(rng):
    """Real ray casting and detector on the symmetric triangle: register, then track."""
    laser = LaserParams()
    world = triangle()

    def detections(world):
        return detect(scan(world, scene_segments(world, MarkerParams()), laser, rng), laser)[:2]

    hyps = register_detections(*detections(world), RegistrationParams(offset=OFFSET))
    assert len(hyps) >= 2
    ekf = MultiEKF.from_hypotheses(hyps, PARAMS)
    v, w = np.array([0.08, 0.05, 0.1]), np.array([0.2, -0.15, 0.05])
    for _ in range(30):
        new = unicycle_step(world, v, w)
        u = [relative_pose(world[r], new[r]) for r in (0, 1)]
        u = [ur + rng.multivariate_normal(np.zeros(3), odometry_cov(ur, PARAMS)) for ur in u]
        world = new
        ekf.predict(u[0], u[1])
        ekf.update_detections(*detections(world))
    q, _, wt = ekf.dominant()
    truth = relative_pose(world[0], world[1])
    assert np.hypot(*(q[:2] - truth[:2])) < 0.03
    assert abs(wrap_angle(q[2] - truth[2])) < np.deg2rad(3.0)
    assert wt > 0.99


def test_wrong_hypothesis_alone_loses_track_but_keeps_its_weight(rng):
    """Weights are relative: with nothing to compare to, a single filter keeps weight 1."""
    world = triangle()
    wrong = relative_pose(world[0], world[2])
    ekf = MultiEKF(wrong[None], np.diag([1e-3, 1e-3, 1e-3])[None], params=PARAMS)
    err, _ = run(world, np.array([0.08, 0.05, 0.1]), np.array([0.2, -0.15, 0.05]), 20, rng,
                 ekf)
    assert err[-1, 0] > 0.3 and err[-1, 2] == 1.0


def test_deterministic_for_a_seed():
    outs = []
    for _ in range(2):
        g = np.random.default_rng(99)
        world = triangle()
        pi_, ci = synthetic_detections(world, 0, g)
        pj, cj = synthetic_detections(world, 1, g)
        ekf = MultiEKF.from_hypotheses(register(pi_, ci, pj, cj,
                                                RegistrationParams(offset=OFFSET)), PARAMS)
        err, _ = run(world, np.array([0.08, 0.05, 0.1]), np.array([0.2, -0.15, 0.05]), 15,
                     g, ekf)
        outs.append((err, ekf.x.copy()))
    assert np.array_equal(outs[0][0], outs[1][0]) and np.array_equal(outs[0][1], outs[1][1])


def test_weights_follow_the_innovation_likelihood():
    """The log-likelihood ratio is p_d N(nu; 0, S) / clutter for an associated detection and
    1 - p_d for a visible marker that nothing explains."""
    truth = np.array([1.0, 0.2, np.pi - 0.1])
    x = np.stack([truth, truth + [0.02, 0.0, 0.0]])
    p0 = np.tile(np.diag([1e-4, 1e-4, 1e-4]), (2, 1, 1))
    prm = MultiEKFParams(offset=OFFSET, merge_distance=1e-3, prune_weight=0.0)
    ekf = MultiEKF(x, p0, params=prm)
    z = marker_predictions(truth, OFFSET)[0]
    c = np.diag([1e-4, 2e-4])
    ll = ekf.update(z[None], c[None], np.zeros((0, 2)), np.zeros((0, 2, 2)))
    for k in range(2):
        zk, hk = marker_predictions(x[k], OFFSET)[0], np.zeros((2, 3))
        hk[:, :2] = np.eye(2)
        hk[:, 2] = [-np.sin(x[k, 2]) * OFFSET, np.cos(x[k, 2]) * OFFSET]
        s = hk @ p0[k] @ hk.T + c
        nu = z - zk
        expect = (np.log(prm.p_detect / prm.clutter_density) - np.log(2 * np.pi)
                  - 0.5 * np.log(np.linalg.det(s)) - 0.5 * nu @ np.linalg.solve(s, nu)
                  + np.log1p(-prm.p_detect))  # j's view of i is visible and unexplained
        assert np.isclose(ll[k], expect)
    assert ll[0] > ll[1] and ekf.weights[0] > ekf.weights[1]
    assert np.isclose(ekf.weights[0] / ekf.weights[1], np.exp(ll[0] - ll[1]))


def test_missed_detection_penalizes_only_markers_that_should_be_seen():
    """Nothing detected: face-on views cost log(1 - p_d) each; an edge-on one costs nothing."""
    x = np.array([[1.0, 0.0, np.pi], [1.0, 0.0, np.pi / 2], [-1.0, 0.0, 0.0]])
    prm = MultiEKFParams(offset=OFFSET, prune_weight=0.0)
    ekf = MultiEKF(x, np.tile(1e-4 * np.eye(3), (3, 1, 1)), params=prm)
    empty = (np.zeros((0, 2)), np.zeros((0, 2, 2)))
    ll = ekf.update(*empty, *empty)
    miss = np.log1p(-prm.p_detect)
    # face to face; j seen edge-on by i (i still face-on for j); j behind i, in i's blind
    # zone, facing i (so j should see i's marker)
    assert np.allclose(ll, [2 * miss, miss, miss])


# ------------------------------------------------------------------- prune, merge, spawn
def test_duplicates_merge_and_weights_add_up():
    x = np.array([[1.0, 0.0, np.pi - 1e-3], [1.001, 0.0, -np.pi + 1e-3], [-1.0, 0.5, 0.0]])
    ekf = MultiEKF(x, np.tile(1e-4 * np.eye(3), (3, 1, 1)), params=PARAMS)
    ekf.update(np.zeros((0, 2)), np.zeros((0, 2, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2)))
    assert len(ekf) == 2  # the first two are one pose across the angle wrap
    assert np.isclose(ekf.weights.sum(), 1.0)


def test_low_weights_are_pruned_but_never_the_best():
    x = np.array([[1.0, 0.0, np.pi], [0.0, 1.0, 0.0]])
    ekf = MultiEKF(x, np.tile(1e-4 * np.eye(3), (2, 1, 1)), weights=[1.0, 1e-6],
                   params=PARAMS)
    ekf.spawn([])
    ekf.update(np.zeros((0, 2)), np.zeros((0, 2, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2)))
    assert len(ekf) == 1 and np.allclose(ekf.x[0], x[0]) and ekf.weights[0] == 1.0


def test_spawn_adds_hypotheses_with_the_given_weight(rng):
    world = triangle()
    pi_, ci = synthetic_detections(world, 0, rng)
    pj, cj = synthetic_detections(world, 1, rng)
    hyps = register(pi_, ci, pj, cj, RegistrationParams(offset=OFFSET))
    ekf = MultiEKF.from_hypotheses(hyps[:1], PARAMS)
    ekf.spawn(hyps[1:2], weight=0.05)
    assert len(ekf) == 2 and np.isclose(ekf.weights[1], 0.05)
    ekf.spawn(hyps[:1], weight=0.05)  # a duplicate of the first: merged into it
    assert len(ekf) == 2 and np.isclose(ekf.weights.sum(), 1.0)


# ------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw", [
    {"gate": 0.0}, {"p_detect": 1.0}, {"p_detect": 0.0}, {"clutter_density": -1.0},
    {"prune_weight": 1.0}, {"merge_distance": float("nan")}, {"odo_rel_xy": -0.1},
    {"offset": float("inf")}, {"perception": 2.0}, {"gate": True},
])
def test_bad_parameters_raise_config_error(kw):
    with pytest.raises(ConfigError):
        MultiEKFParams(**kw)


def test_bad_inputs_raise_config_error():
    with pytest.raises(ConfigError):
        MultiEKF(np.zeros((0, 3)), np.zeros((0, 3, 3)))
    with pytest.raises(ConfigError):
        MultiEKF(np.zeros((1, 3)), np.eye(3)[None], weights=[0.0])
    with pytest.raises(ConfigError):
        MultiEKF.from_hypotheses([])
    ekf = MultiEKF(np.zeros((1, 3)), np.eye(3)[None])
    with pytest.raises(ConfigError):
        ekf.predict([0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(ConfigError):
        ekf.predict([np.nan, 0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(ConfigError):
        ekf.update(np.zeros((2, 2)), np.zeros((1, 2, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2)))
    with pytest.raises(ConfigError):
        ekf.spawn([], weight=1.5)


def test_single_pose_path_of_compose_and_inverse_equals_the_array_path(rng):
    """compose/inverse of (3,) poses take a scalar path: same numbers as the array path."""
    a = rng.uniform(-4, 4, (500, 3))
    b = rng.uniform(-4, 4, (500, 3))
    a[:5, 2], b[:5, 2] = np.pi, -np.pi  # the wrap's edge
    many_c, many_i = compose(a, b), inverse(a)
    one_c = np.array([compose(x, y) for x, y in zip(a, b, strict=True)])
    one_i = np.array([inverse(x) for x in a])
    assert np.allclose(one_c, many_c, rtol=0, atol=1e-15)
    assert np.allclose(one_i, many_i, rtol=0, atol=1e-15)
    assert np.all(one_c[:, 2] > -np.pi) and np.all(one_i[:, 2] > -np.pi)


@pytest.mark.slow
@pytest.mark.parametrize("incidence_deg", [0.0, 40.0, 70.0, 78.0])
def test_nees_within_chi_square_bounds_with_the_laser_detector(incidence_deg):
    """Real scans and the detector, j's marker seen at ``incidence_deg`` from its normal (up
    to the detector's 80 deg): over 30 independent runs the mean NEES after 2 s is within
    the 99 % bounds of chi2(3 N) / N, and the same check rejects a covariance off by a
    factor 2 either way (so it could fail)."""
    from scipy.stats import chi2

    from encircle_core.sensing.compiled import detect_compiled, scan_compiled

    laser = LaserParams()
    n_runs, steps = 30, 20
    nees = np.empty(n_runs)
    for n in range(n_runs):
        g = np.random.default_rng(1000 + n)
        world = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, np.pi + np.deg2rad(incidence_deg)]])
        p0 = np.diag([1e-4, 1e-4, 1e-4])
        x0 = relative_pose(world[0], world[1]) + g.multivariate_normal(np.zeros(3), p0)
        ekf = MultiEKF(x0[None], p0[None], params=PARAMS)
        v, w = np.array([0.03, 0.02]), np.array([0.02, -0.02])
        for _ in range(steps):
            new = unicycle_step(world, v, w)
            u = [relative_pose(world[r], new[r]) for r in (0, 1)]
            u = [ur + g.multivariate_normal(np.zeros(3), odometry_cov(ur, PARAMS)) for ur in u]
            world = new
            ekf.predict(u[0], u[1])
            ekf.update_detections(*detect_compiled(
                scan_compiled(world, scene_segments(world, MarkerParams()), laser, g), laser))
        e = ekf.x[0] - relative_pose(world[0], world[1])
        e[2] = wrap_angle(e[2])
        nees[n] = e @ np.linalg.solve(ekf.P[0], e)
    assert len(ekf) == 1
    lo, hi = chi2.ppf([0.005, 0.995], 3 * n_runs) / n_runs
    assert lo <= nees.mean() <= hi, nees.mean()
    assert not lo <= 2 * nees.mean() <= hi and not lo <= 0.5 * nees.mean() <= hi
