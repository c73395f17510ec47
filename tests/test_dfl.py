"""DFL tracker: from an offset start the tracking error decays exponentially at the rate
its gains set (roots of s^2 + K_d s + K_p), and the singular set is handled."""

import numpy as np
import pytest

from encircle_core.control.dfl import TrackerGains, dfl_control, init_xi, xi_step
from encircle_core.control.flatness import cartesian_reference, flat_map
from encircle_core.control.unicycle import unicycle_step
from encircle_core.errors import ConfigError


def circle(t, R=0.5, Om=0.06):
    z = np.zeros_like(t)
    return cartesian_reference(z + R, z, z, Om * t, z + Om, z)


@pytest.mark.slow
@pytest.mark.parametrize("Kp,Kd", [(0.5, 1.5), (2.0, 3.0), (1.0, 2.0)])
def test_error_decays_at_gain_rate(Kp, Kd):
    gains = TrackerGains(Kp, Kd, xi_min=1e-4)
    h, T = 0.002, 25.0
    pose = np.array([[0.7, -0.1, 2.0]])  # offset in position and heading
    xi = np.array([0.03])
    ts = np.arange(0, T, h)
    err = np.empty(len(ts))
    for k, t in enumerate(ts):
        ref = circle(np.array([t]))
        err[k] = np.hypot(ref.x[0] - pose[0, 0], ref.y[0] - pose[0, 1])
        a, w = dfl_control(ref, pose[:, 0], pose[:, 1], pose[:, 2], xi, gains)
        pose = unicycle_step(pose, xi, w, h)
        xi = xi_step(xi, a, h, gains)
    assert np.all(xi > 0)
    sl = (ts > 10) & (err > 1e-9)
    slope = -np.polyfit(ts[sl], np.log(err[sl]), 1)[0]
    # a double root (Kd^2 = 4 Kp) carries a factor t: allow its finite-window bias
    tol = 0.12 if np.isclose(Kd**2, 4 * Kp) else 0.03
    assert slope == pytest.approx(gains.rate, rel=tol)
    assert err[-1] < 1e-3 * err[0]


def test_rate_property():
    assert TrackerGains(0.5, 1.5).rate == pytest.approx(0.5)
    assert TrackerGains(4.0, 2.0).rate == pytest.approx(1.0)  # complex pair: Kd / 2


def test_singular_set_kept_away():
    gains = TrackerGains(xi_min=0.01)
    assert init_xi(np.array([0.0, 0.2]), gains).tolist() == [0.01, 0.2]
    # a strong braking command cannot drive xi through zero
    assert xi_step(np.array([0.02]), np.array([-10.0]), 0.1, gains)[0] == 0.01
    ref = circle(np.array([0.0]))
    _, w = dfl_control(ref, np.array([0.0]), np.array([0.0]), np.array([0.0]),
                       np.array([0.0]), gains)
    assert np.isfinite(w).all()


@pytest.mark.parametrize("bad", [dict(Kp=0.0), dict(Kd=-1.0), dict(xi_min=np.nan)])
def test_bad_gains(bad):
    with pytest.raises(ConfigError):
        TrackerGains(**bad)


def test_flat_reference_start_has_no_tracking_transient():
    """Started on its reference (pose and speed from the flatness map), the robot stays on
    it: the DFL only corrects what the flatness map does not already provide."""
    gains = TrackerGains()
    z = np.zeros(1)
    h = 0.01
    ref0 = flat_map(z + 0.5, z, z, z, z + 0.06, z)
    pose = np.array([[0.5, 0.0, ref0.theta[0]]])
    xi = init_xi(ref0.v, gains)
    worst = 0.0
    for k in range(2000):
        ref = circle(np.array([k * h]))
        worst = max(worst, np.hypot(ref.x[0] - pose[0, 0], ref.y[0] - pose[0, 1]))
        a, w = dfl_control(ref, pose[:, 0], pose[:, 1], pose[:, 2], xi, gains)
        pose = unicycle_step(pose, xi, w, h)
        xi = xi_step(xi, a, h, gains)
    assert worst < 1e-4
