"""The batched localizer bank: the compiled kernel against the plain numpy reference, and the
occlusion model of the visibility prediction."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.kernel import localization as kernel
from encircle_core.localization import MultiEKF, MultiEKFParams, RegistrationParams
from encircle_core.localization.bank import LocalizerBank, pack_params
from encircle_core.localization.se2 import relative_pose
from encircle_core.localization.visibility import occluded
from encircle_core.sensing import LaserParams, MarkerParams, detect, scan, scene_segments

OFFSET = MarkerParams().offset
REG = RegistrationParams(offset=OFFSET)
EKF = MultiEKFParams(offset=OFFSET, p_detect=0.5)
CARRIERS = [1, 2, 3, -1]


def _world_steps(steps, rng):
    """Three robots turning about a target, with noisy odometry and real scans."""
    ang = np.deg2rad([10.0, 130.0, 250.0])
    world = np.vstack([np.stack([0.6 * np.cos(ang), 0.6 * np.sin(ang), ang + np.pi / 2], -1),
                       [0.0, 0.0, 0.0]])
    v, w = np.array([0.05, 0.04, 0.06, 0.0]), np.array([0.1, 0.08, 0.12, 0.0])
    laser = LaserParams()
    for _ in range(steps):
        new = world.copy()
        new[:, 0] += v * 0.1 * np.cos(world[:, 2])
        new[:, 1] += v * 0.1 * np.sin(world[:, 2])
        new[:, 2] += w * 0.1
        u = relative_pose(world, new) + 1e-3 * rng.standard_normal((4, 3)) * (v[:, None] > 0)
        world = new
        yield u, detect(scan(world, scene_segments(world, MarkerParams()), laser, rng), laser)


@pytest.mark.parametrize("occlusion", [True, False])
def test_compiled_bank_equals_the_reference_to_round_off(occlusion):
    """Same inputs, same filters: every state, covariance and weight equal to round-off."""
    ekf = MultiEKFParams(offset=OFFSET, p_detect=0.5, occlusion=occlusion)
    fast, ref = (LocalizerBank(REG, ekf, 0.01, b) for b in ("compiled", "reference"))
    heard = {i: [c for c in CARRIERS if c != i] for i in CARRIERS[:3]}
    worst, n_hyp = np.zeros(3), 0
    for k, (u, dets) in enumerate(_world_steps(150, np.random.default_rng(3))):
        for bank in (fast, ref):
            bank.step(CARRIERS, u, dets, heard, respawn=k % 10 == 0)
        assert fast.filters.keys() == ref.filters.keys()
        for key, a in fast.filters.items():
            b = ref.filters[key]
            assert len(a) == len(b)
            n_hyp += len(a)
            worst = np.maximum(worst, [np.abs(a.x - b.x).max(),
                                       (np.abs(a.P - b.P) / np.abs(b.P).max()).max(),
                                       np.abs(a.logw - b.logw).max()])
    assert len(fast.filters) == 9 and n_hyp > 1000
    # states to 1e-9 m / rad, covariances to 1e-7 of their largest entry, log-weights to
    # 1e-7: the registration's covariances are central differences (step 1e-6), so their
    # round-off is about 1e-10 relative, and log-weights add up hundreds of log-likelihoods
    assert worst[0] < 1e-9 and worst[1] < 1e-7 and worst[2] < 1e-7, worst


def test_dropping_unheard_carriers_and_observers():
    bank = LocalizerBank(REG, EKF)
    heard = {i: [c for c in CARRIERS if c != i] for i in CARRIERS[:3]}
    steps = _world_steps(60, np.random.default_rng(0))
    for u, dets in steps:
        bank.step(CARRIERS, u, dets, heard)
    i = next(k[0] for k in bank.filters if k[1] == -1)
    assert bank.estimate(i, -1) is not None
    bank.drop_observer(i)
    assert not any(k[0] == i for k in bank.filters) and bank.estimate(i, -1) is None
    assert any(k[1] == -1 for k in bank.filters)
    heard = {2: [1, 3], 3: [1, 2]}  # nobody hears the target any more
    u, dets = next(_world_steps(1, np.random.default_rng(1)))
    bank.step(CARRIERS, u, dets, heard)
    assert not any(k[1] == -1 for k in bank.filters)
    assert set(bank.dominants()) == set(bank.filters)


def test_bad_backend_and_shapes_raise_config_error():
    with pytest.raises(ConfigError):
        LocalizerBank(REG, EKF, backend="fast")
    with pytest.raises(ConfigError):
        LocalizerBank(REG, EKF, spawn_weight=1.0)
    u, dets = next(_world_steps(1, np.random.default_rng(1)))
    with pytest.raises(ConfigError):
        LocalizerBank(REG, EKF).step(CARRIERS, u[:3], dets, {1: [2]})


def test_occlusion_kernel_matches_the_reference(rng):
    prm = EKF
    z = rng.uniform(-2, 2, (400, 2))
    o = z + rng.normal(0, 0.3, (400, 2)) * rng.uniform(0.1, 2, (400, 1))
    want = occluded(z, o[:, None], prm.marker_half_width, prm.occluder_radius,
                    prm.occlusion_depth, prm.occlusion_pad)
    got = [kernel.occluded(*z[k], *o[k], prm.marker_half_width, prm.occluder_radius,
                           prm.occlusion_depth, prm.occlusion_pad) for k in range(len(z))]
    assert np.array_equal(want, got) and 50 < want.sum() < 350


def test_a_marker_hidden_behind_another_costs_no_missed_detection():
    """j's marker straight behind a detected third carrier: no penalty with occlusion, the
    usual log(1 - p_d) without; one beside the occluder is penalized either way."""
    behind = np.array([1.5, 0.0, 0.0])  # j 1.5 m ahead, its marker facing i
    beside = np.array([1.5, 0.6, 0.0])
    occluder = np.array([[0.8, 0.0]])  # a detection of a third carrier's marker
    cov = 1e-4 * np.eye(2)[None]
    miss = np.log1p(-0.5)
    for occlusion, expect in ((True, [0.0, miss]), (False, [miss, miss])):
        prm = MultiEKFParams(offset=OFFSET, p_detect=0.5, occlusion=occlusion,
                             prune_weight=0.0)
        ekf = MultiEKF(np.stack([behind, beside]), np.tile(1e-4 * np.eye(3), (2, 1, 1)),
                       params=prm)
        # j's view of i is out of its field (i behind j): only i's view counts
        ll = ekf.update(occluder, cov, np.zeros((0, 2)), np.zeros((0, 2, 2)))
        assert np.allclose(ll, expect)


def test_an_estimated_third_carrier_occludes_the_view_from_j():
    """``others`` (i's estimate of a third carrier, in i's frame) is mapped into j's frame by
    the hypothesis: between i and j it hides i's marker from j, beside them it does not."""
    x = np.array([[1.5, 0.0, np.pi]])  # j 1.5 m ahead of i, facing i
    z = np.array([[1.55, 0.0]])  # i detects j's marker where it should be
    empty = (np.zeros((0, 2)), np.zeros((0, 2, 2)))
    ll = {}
    for name, others in (("between", [[0.75, 0.0]]), ("beside", [[0.75, 0.8]])):
        ekf = MultiEKF(x, 1e-4 * np.eye(3)[None], params=EKF)
        ll[name] = ekf.update(z, 1e-4 * np.eye(2)[None], *empty, others=np.array(others))[0]
    assert np.isclose(ll["beside"] - ll["between"], np.log1p(-0.5))


def test_pack_params_orders_the_kernel_vector():
    v, blind = pack_params(EKF)
    assert v.shape == (kernel.N_PARAMS,) and blind.shape == (0, 2)
    assert v[kernel.K_PD] == 0.5 and v[kernel.K_OFFSET] == OFFSET
    assert v[kernel.K_OCC] == 1.0 and v[kernel.K_COSINC] == pytest.approx(np.cos(EKF.max_incidence))
