"""python-control analyses of the planner's error dynamics against the planner as
implemented in encircle_core (analysis.design.linear)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from analysis.design.linear import (
    c2d_vs_implementation,
    error_step_response,
    implemented_transition,
    planner_system,
    pole_map,
)
from encircle_core.control.exosystems import PlannerGains
from proofs.lyapunov import ring

GAINS = {1: PlannerGains(1, 0.5, 0.1, 0.1, Omega=0.06),
         2: PlannerGains(2, 0.5, 0.1, 0.3, s=10.0),
         3: PlannerGains(3, 0.5, 0.1, 0.5, K_Omega=0.05)}


@pytest.mark.parametrize("version", [1, 2, 3])
@pytest.mark.parametrize("n", [2, 3, 4, 7])
def test_implemented_planner_is_euler_not_zoh(version, n):
    """One step of the implementation equals python-control's Euler map ``I + A dt`` to
    round-off, and differs from ``c2d`` (ZOH, ``exp(A dt)``) by exactly
    ``exp(A dt) - I - A dt`` (O(dt^2))."""
    dt = 0.05
    r = c2d_vs_implementation(GAINS[version], n, dt)
    assert r["agrees"] and r["euler_error"] < 1e-10
    assert r["zoh_error"] == pytest.approx(r["zoh_predicted"], rel=1e-4)
    A = np.asarray(planner_system(GAINS[version], n).A)
    bound = 0.5 * (np.linalg.norm(A, 2) * dt) ** 2 * np.exp(np.linalg.norm(A, 2) * dt)
    assert 0 < r["zoh_error"] <= bound


@pytest.mark.parametrize("version", [1, 2, 3])
def test_wrong_step_fails_the_comparison(version):
    """The comparison can fail: the model discretized at 2 dt (or 0.9 dt) disagrees."""
    for h_model in (0.1, 0.045):
        r = c2d_vs_implementation(GAINS[version], 4, 0.05, h_model=h_model)
        assert not r["agrees"] and r["euler_error"] > 1e-4


def test_transition_measured_on_the_implementation_not_a_copy():
    """The measured map changes with the implementation's gains: K_phi doubled gives
    ``I + 2 K_phi dt (C - I)`` on 1'e = 0, not the model's map."""
    n, dt = 5, 0.05
    g2 = PlannerGains(1, 0.5, 0.1, 0.2, Omega=0.06)
    M = implemented_transition(g2, n, dt)
    W = ring.subspace_basis(1, n)
    L = ring.circulant_C(n) - np.eye(n)
    assert np.allclose(W.T @ M @ W, W.T @ (np.eye(n) + 0.2 * dt * L) @ W, atol=1e-10)
    assert not np.allclose(W.T @ M @ W, W.T @ expm(0.2 * dt * L) @ W, atol=1e-8)


def test_pole_map_matches_the_appendix_spectrum():
    for n in (2, 3, 4, 6):
        poles = pole_map(GAINS[1], n, Kp=1.0, Kd=2.0)
        want = np.repeat(-0.1 * ring.mode_m(n, ring.frequencies(n)), 2)[: n - 1]
        assert np.allclose(np.sort(poles["planner"].real), np.sort(want))
        assert np.allclose(poles["tracker"], [-1.0, -1.0])
        assert np.allclose(poles["radius"], [-0.1])
    # Version 2: the real parts are -K_phi m_k, imaginary parts +-sin(2 pi k / n) / s
    poles = pole_map(GAINS[2], 5, Kp=1.0, Kd=3.0)["planner"]
    assert np.allclose(np.sort(np.abs(poles.imag)), np.sort(np.repeat(
        np.abs(ring.mode_sin(5, ring.frequencies(5))) / 10.0, 2)))


def test_error_step_response_settles_to_the_static_gain():
    """A constant push on one robot's phase rate: e_phi settles where A e = -b u; the
    entries sum to zero (1'e = 0)."""
    n = 4
    T = np.linspace(0, 200, 2001)
    t, y = error_step_response(GAINS[1], n, T)
    A = np.asarray(planner_system(GAINS[1], n).A)
    L = ring.circulant_C(n) - np.eye(n)
    final = -np.linalg.pinv(A) @ L[:, 0]
    assert np.allclose(y[:, -1], final, atol=1e-6)
    assert np.allclose(y.sum(axis=0), 0, atol=1e-9)
