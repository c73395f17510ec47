"""The compiled pieces of the laser loop around the agents (``kernel/onboard.py``) against
their numpy references, bit for bit: the carriers' odometry readings and the dominance
log's check; each compiles one signature for the arrays the loop gives it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import encircle_core as ec
from encircle_core.kernel import onboard
from encircle_core.localization.dominance import DominanceLog, true_dominates
from encircle_core.localization.se2 import relative_pose_rows
from encircle_core.sim.agent import AgentParams, odometry_readings


def _poses(rng: np.random.Generator, n: int) -> np.ndarray:
    """World poses, headings over the whole circle (both sides of the wrap)."""
    return np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-np.pi, np.pi, n)])


@pytest.mark.parametrize("bias", [0.0, 0.02])
def test_compiled_odometry_readings_are_the_numpy_readings_bit_for_bit(bias):
    rng = np.random.default_rng(11)
    p0 = _poses(rng, 20000)
    p1 = p0 + rng.normal(0.0, 0.01, p0.shape)
    p1[:, 2] = np.pi - np.abs(p1[:, 2] - np.pi)  # some steps across +-pi
    p1[:50] = p0[:50]  # standing carriers: noise-free increments of round-off size
    prm = dataclasses.replace(AgentParams(), odo_bias=bias)
    want = odometry_readings(relative_pose_rows(p0, p1), prm, np.random.default_rng(3), 0.05)
    normals = np.random.default_rng(3).standard_normal(p0.shape)  # the same one draw
    got = onboard.odometry_readings_compiled(p0, p1, normals, prm.odo_rel_xy,
                                             prm.odo_rel_theta, prm.odo_theta_per_m,
                                             prm.odo_bias, 0.05)
    np.testing.assert_array_equal(got, want)
    assert np.abs(got[:50]).max() < 1e-12 < np.abs(got[50:] - relative_pose_rows(p0, p1)[50:]).min()


def test_compiled_dominance_flags_are_true_dominates_of_the_relative_truth():
    rng = np.random.default_rng(12)
    world = _poses(rng, 30)
    obs, car = rng.integers(0, 30, 50000), rng.integers(0, 30, 50000)
    truth = relative_pose_rows(world[obs], world[car])
    est = truth + rng.normal(0.0, 0.04, truth.shape) * rng.choice([0.3, 1.0, 3.0], (50000, 1))
    est[:, 2] = np.where(rng.random(50000) < 0.2, -truth[:, 2], est[:, 2])  # across the wrap
    est[::97] = np.nan
    est[5::97, 1] = np.inf
    tol = float(np.deg2rad(5.0))
    ok, has = onboard.dominance_flags_compiled(world, obs, car, est, 0.05, tol)
    np.testing.assert_array_equal(has, np.isfinite(est).all(axis=-1))
    np.testing.assert_array_equal(ok, true_dominates(est, truth, 0.05, tol))
    assert 0.2 < ok.mean() < 0.8  # both answers are common: the comparison is not vacuous


def test_the_dominance_log_counts_the_same_with_either_backend():
    rng = np.random.default_rng(13)
    carriers = [1, 2, 3, -1]
    logs = {b: DominanceLog(backend=b) for b in ("compiled", "reference")}
    for _ in range(60):
        world = _poses(rng, len(carriers))
        dominants = {}
        for i, j in [(1, 2), (1, -1), (2, 3), (3, -1), (2, -1)]:
            if rng.random() < 0.2:
                continue  # no filter on this pair at this scan
            truth = relative_pose_rows(world[[carriers.index(i)]], world[[carriers.index(j)]])
            dominants[(i, j)] = truth[0] + rng.normal(0.0, 0.04, 3)
        for log in logs.values():
            log.record(dominants, carriers, world)
    summary = logs["compiled"].summary()
    assert summary == logs["reference"].summary()
    assert 0.0 < summary["overall"] < 1.0


def test_the_loop_compiles_one_signature_of_each_onboard_kernel():
    """The arrays the laser loop hands these kernels are of one type: a second signature
    would compile at run time (and race on numba's cache under parallel workers)."""
    for seed in (1, 2):
        ec.simulate("paper-fig4", duration=3.0, seed=seed)
    for kernel in (onboard.odometry_rows, onboard.dominance_rows):
        assert len(kernel.signatures) == 1, kernel
