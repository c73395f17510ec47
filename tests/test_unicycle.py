"""Unicycle: exact integration for held inputs, and wheel-speed saturation."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from encircle_core.control.unicycle import RobotParams, saturate_wheels, unicycle_step


@given(v=st.floats(-0.5, 0.5), w=st.floats(-8, 8), th=st.floats(-3.1, 3.1),
       h=st.floats(1e-3, 1.0))
def test_exact_for_held_inputs(v, w, th, h):
    p0 = np.array([0.3, -0.2, th])
    sol = solve_ivp(lambda t, x: [v * np.cos(x[2]), v * np.sin(x[2]), w], (0, h), p0,
                    rtol=1e-11, atol=1e-13)
    p1 = unicycle_step(p0[None], np.array([v]), np.array([w]), h)[0]
    assert np.allclose(p1[:2], sol.y[:2, -1], atol=1e-9)
    assert np.isclose(np.exp(1j * p1[2]), np.exp(1j * sol.y[2, -1]), atol=1e-9)


@given(v=st.floats(-2, 2), w=st.floats(-50, 50))
def test_saturation_keeps_curvature_and_limit(v, w):
    rp = RobotParams()
    vs, ws = saturate_wheels(np.array([v]), np.array([w]), rp)
    wheels = np.abs(vs) + np.abs(ws) * rp.wheel_base / 2
    assert wheels[0] <= rp.max_wheel_speed * (1 + 1e-12)
    assert np.isclose(vs[0] * w, ws[0] * v, atol=1e-12)  # same curvature
    if abs(v) + abs(w) * rp.wheel_base / 2 <= rp.max_wheel_speed:
        assert vs[0] == v and ws[0] == w
