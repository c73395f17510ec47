"""Symbolic derivations of ``proofs`` against the numeric implementation in ``encircle_core``."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from encircle_core.control.dfl import TrackerGains, dfl_control
from encircle_core.control.exosystems import PlannerGains, phase_rates, radius_step
from encircle_core.control.flatness import flat_map
from encircle_core.control.geometry import polar_of_pose, wrap_angle
from encircle_core.control.ordering import RingNeighbours, ring_neighbours
from encircle_core.control.unicycle import unicycle_step
from proofs import dfl
from proofs import kinematics as kin
from proofs.reference import Case, augmented, ring


def test_flat_map_matches_encircle_core(rng: np.random.Generator) -> None:
    fm = kin.flat_map_numeric()
    r0 = rng.uniform(0.2, 3.0, 500)
    r1, r2, p1, p2 = (rng.uniform(-1, 1, 500) for _ in range(4))
    p0 = rng.uniform(-np.pi, np.pi, 500)
    g, v, om, th = fm(r0, r1, r2, p0, p1, p2)
    ref = flat_map(r0, r1, r2, p0, p1, p2)
    np.testing.assert_allclose(v, ref.v, rtol=1e-12)
    np.testing.assert_allclose(g, ref.gamma, atol=1e-12)
    np.testing.assert_allclose(om, ref.omega, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(wrap_angle(th - ref.theta), 0.0, atol=1e-12)


@pytest.mark.slow
def test_polar_model_matches_unicycle_motion(rng: np.random.Generator) -> None:
    der = kin.polar_model_derived()
    import sympy as sp

    f = sp.lambdify((kin.rho, kin.gamma, kin.v, kin.omega),
                    (der["rho_dot"], der["gamma_dot"], der["phi_dot"]), "numpy")
    pose = np.column_stack([rng.uniform(-2, 2, 200), rng.uniform(-2, 2, 200),
                            rng.uniform(-np.pi, np.pi, 200)])
    v, om, h = rng.uniform(0.05, 0.3, 200), rng.uniform(-1, 1, 200), 1e-6
    p0, p1 = polar_of_pose(pose), polar_of_pose(unicycle_step(pose, v, om, h))
    fd = wrap_angle(p1 - p0) / h
    rd, gd, phd = f(p0[:, 0], p0[:, 1], v, om)
    np.testing.assert_allclose(fd[:, 0], rd, atol=1e-5)
    np.testing.assert_allclose(fd[:, 1], gd, atol=1e-4)
    np.testing.assert_allclose(fd[:, 2], phd, atol=1e-4)
    # the paper's gamma' (without v) does not match
    assert np.max(np.abs(fd[:, 1] - (np.sin(p0[:, 1]) / p0[:, 0] - om))) > 0.1


def test_dfl_law_matches_encircle_core(rng: np.random.Generator) -> None:
    n = 300
    th = rng.uniform(-np.pi, np.pi, n)
    xi = rng.uniform(0.05, 0.5, n)
    y = rng.uniform(-1, 1, (n, 2))
    u = rng.uniform(-1, 1, (n, 2))
    vel = xi[:, None] * np.column_stack([np.cos(th), np.sin(th)])
    # zero tracking error, so the virtual input is u = y_d''
    ref = SimpleNamespace(x=y[:, 0], y=y[:, 1], dx=vel[:, 0], dy=vel[:, 1], ddx=u[:, 0],
                          ddy=u[:, 1])
    a_ref, om_ref = dfl_control(ref, y[:, 0], y[:, 1], th, xi, TrackerGains())
    a, om = dfl.cartesian_law_numeric(u, th, xi)
    np.testing.assert_allclose(a, a_ref, atol=1e-12)
    np.testing.assert_allclose(om, om_ref, atol=1e-10)


def test_eq2_closed_form_matches_radius_step(rng: np.random.Generator) -> None:
    import sympy as sp

    sol = sp.lambdify((kin.t, kin.R, kin.K_rho, kin.rho0), kin.eq2_solution(), "numpy")
    g = PlannerGains(version=1, R=0.5, K_rho=0.7, K_phi=1.0, Omega=0.06)
    rho0 = rng.uniform(0.05, 3.0, 50)
    for h in (0.01, 1.0, 5.0):
        np.testing.assert_allclose(radius_step(rho0, g, h), sol(h, 0.5, 0.7, rho0), rtol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 10])
def test_appendix_matrices_match_ring_neighbours(n: int, rng: np.random.Generator) -> None:
    C, D, b, g = ring(n)
    phi = np.sort(rng.uniform(0, 2 * np.pi, n))
    nb = ring_neighbours(phi)
    np.testing.assert_allclose(nb.phase_error, (C - np.eye(n)) @ phi + b, atol=1e-12)
    np.testing.assert_allclose(nb.delta, D @ phi + g, atol=1e-12)


def _fixed(phi: np.ndarray) -> RingNeighbours:
    """Fixed-index neighbours (Appendix): succ i+1, pred i-1, unwrapped gaps."""
    n = phi.size
    ahead = np.concatenate([np.diff(phi), [phi[0] + 2 * np.pi - phi[-1]]])
    idx = np.arange(n)
    return RingNeighbours((idx + 1) % n, (idx - 1) % n, ahead, np.roll(ahead, 1))


@pytest.mark.parametrize("version", [1, 2, 3])
def test_planner_rates_match_appendix_flow(version: int, rng: np.random.Generator) -> None:
    for n in (1, 2, 3, 6):
        phi = np.sort(rng.uniform(0, 2 * np.pi, n))
        Om = rng.uniform(-1, 1, n)
        xi = rng.uniform(-1, 1, n)
        case = Case(version, tuple(phi), K_phi=0.8, Omega=0.3, s=2.0, K_Omega=0.4,
                    xi=tuple(xi), Omega0=tuple(Om))
        A, z = augmented(case)
        rates = A @ z
        gains = PlannerGains(version=version, R=1.0, K_rho=1.0, K_phi=0.8, Omega=0.3, s=2.0,
                             K_Omega=0.4)
        dphi, dOm = phase_rates(_fixed(phi), Om, xi, gains)
        np.testing.assert_allclose(dphi, rates[:n], atol=1e-12)
        if version == 3:
            np.testing.assert_allclose(dOm, rates[n:2 * n], atol=1e-12)
