"""The flatness map: a unicycle fed v^r, omega^r from the reference start reproduces
rho^r and phi^r (round trip), on analytic references and on the planner's own flow."""

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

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


def min_speed(args: tuple[float, ...], T: float) -> float:
    """The smallest reference speed over ``[0, T]``: the least of a fine grid, refined
    between its neighbours (a coarse grid steps over a zero of ``phi'`` when rho is
    constant, as with R = rho0 = 1, Om = 0.5, A = -1, c = 1 at t = ln 2)."""
    ts = np.linspace(0.0, T, 4001)
    v = flat_map(*reference(ts, *args)).v
    k = int(np.argmin(v))
    res = minimize_scalar(lambda t: flat_map(*reference(np.array([t]), *args)).v[0],
                          bounds=(ts[max(k - 1, 0)], ts[min(k + 1, ts.size - 1)]),
                          method="bounded", options={"xatol": 1e-12})
    return float(min(v[k], res.fun))


def test_min_speed_finds_the_zero_between_grid_points():
    singular = (1.0, 1.0, 1.0, 0.0, 0.5, -1.0, 1.0)   # phi' = 0 at t = ln 2, rho' = 0
    assert min_speed(singular, 20.0) < 1e-6
    assert min_speed((1.0, 1.002, 1.0, 0.0, 0.5, -1.0, 1.0), 20.0) == \
        pytest.approx(1e-3, rel=1e-3)                 # |rho'| = K (rho0 - R) / 2 there


@settings(max_examples=25, deadline=None)
@given(R=st.floats(0.3, 2.0), rho0=st.floats(0.3, 3.0), K=st.floats(0.05, 1.0),
       phi0=st.floats(-3, 3), Om=st.floats(0.05, 1.0), A=st.floats(-1, 1),
       c=st.floats(0.1, 1.0))
@example(R=1.0, rho0=1.003, K=1.0, phi0=0.0, Om=0.5, A=-1.0, c=1.0)  # v^r down to 1.5e-3
@pytest.mark.slow
def test_round_trip(R, rho0, K, phi0, Om, A, c):
    args = (R, rho0, K, phi0, Om, A, c)
    T = 20.0
    # the map is singular where the reference speed is 0 (gamma^r jumps by pi there, which
    # no unicycle follows): references that reach it within T are outside its domain
    assume(min_speed(args, T) >= 1e-3)
    r0 = reference(0.0, *args)
    ref0 = flat_map(*r0)
    pose0 = pose_of_polar(np.array([r0[0][0], ref0.gamma[0], r0[3][0]]))

    def rhs(t, x):
        ref = flat_map(*reference(t, *args))
        v, w = ref.v[0], ref.omega[0]
        return [v * np.cos(x[2]), v * np.sin(x[2]), w]

    ts = np.linspace(0, T, 401)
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
