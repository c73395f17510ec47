"""The flatness map: a unicycle fed v^r, omega^r from the reference start reproduces
rho^r and phi^r (round trip), on analytic references and on the planner's own flow."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from encircle_core.control.flatness import cartesian_reference, flat_map
from encircle_core.control.geometry import polar_of_pose, pose_of_polar


def reference(t, R, rho0, K, phi0, Om, A, c):
    """rho = R + (rho0 - R) e^{-K t}; phi = phi0 + Om t + A (1 - e^{-c t})."""
    e, f = np.exp(-K * t), np.exp(-c * t)
    rho = R + (rho0 - R) * e
    drho, ddrho = -K * (rho0 - R) * e, K**2 * (rho0 - R) * e
    phi = phi0 + Om * t + A * (1 - f)
    dphi, ddphi = Om + A * c * f, -A * c**2 * f
    return [np.atleast_1d(np.asarray(x, float)) for x in (rho, drho, ddrho, phi, dphi, ddphi)]


@settings(max_examples=25, deadline=None)
@given(R=st.floats(0.3, 2.0), rho0=st.floats(0.3, 3.0), K=st.floats(0.05, 1.0),
       phi0=st.floats(-3, 3), Om=st.floats(0.05, 1.0), A=st.floats(-1, 1),
       c=st.floats(0.1, 1.0))
def test_round_trip(R, rho0, K, phi0, Om, A, c):
    args = (R, rho0, K, phi0, Om, A, c)
    r0 = reference(0.0, *args)
    ref0 = flat_map(*r0)
    if ref0.v[0] < 1e-3:
        return
    pose0 = pose_of_polar(np.array([r0[0][0], ref0.gamma[0], r0[3][0]]))

    def rhs(t, x):
        ref = flat_map(*reference(t, *args))
        v, w = ref.v[0], ref.omega[0]
        return [v * np.cos(x[2]), v * np.sin(x[2]), w]

    T = 20.0
    # the reference speed must stay away from 0 (the singular set of the map)
    ts = np.linspace(0, T, 401)
    assert np.all(flat_map(*reference(ts, *args)).v > 1e-6)
    sol = solve_ivp(rhs, (0, T), pose0, t_eval=ts, rtol=1e-10, atol=1e-12)
    pol = polar_of_pose(sol.y.T)
    rho, _, _, phi, _, _ = reference(ts, *args)
    assert np.allclose(pol[:, 0], rho, atol=1e-6)
    assert np.allclose(np.exp(1j * pol[:, 2]), np.exp(1j * phi), atol=1e-6)
    ref = flat_map(*reference(ts, *args))
    assert np.allclose(np.exp(1j * pol[:, 1]), np.exp(1j * ref.gamma), atol=1e-5)


def test_cartesian_reference_derivatives():
    args = (0.5, 1.4, 0.3, 0.2, 0.06, 0.7, 0.4)
    t = np.linspace(0, 10, 2001)
    ref = cartesian_reference(*reference(t, *args))
    dt = t[1] - t[0]
    assert np.allclose(np.gradient(ref.x, dt)[5:-5], ref.dx[5:-5], atol=1e-5)
    assert np.allclose(np.gradient(ref.dy, dt)[5:-5], ref.ddy[5:-5], atol=1e-5)


def test_steady_circle():
    ref = flat_map(*reference(np.array([0.0]), 0.5, 0.5, 0.1, 0.0, 0.06, 0.0, 1.0))
    assert ref.v[0] == pytest.approx(0.03)
    assert ref.omega[0] == pytest.approx(0.06)
    assert ref.gamma[0] == pytest.approx(np.pi / 2)


def test_singular_set_is_reported_as_zero_speed():
    ref = flat_map(*[np.array([x]) for x in (0.5, 0.0, 0.0, 1.0, 0.0, 0.0)])
    assert ref.v[0] == 0.0 and ref.omega[0] == 0.0
