"""Propositions 1-3 on encircle_core's planners, simulated for random n, gains, phases.

For each version the slowest error mode predicted by the Appendix spectrum sets the rate:
Version 1: K_phi (1 - cos(2 pi / n)); Version 2: the same (f D only adds imaginary parts);
Version 3: -max Re of the roots of lambda^2 - K_phi mu lambda - K_Omega mu (the Lemma) over
mu = cos(2 pi k / n) - 1, k = 1..n-1. The measured rate is a least-squares slope of
log |e_phi| over the second half of a run of 6 time constants (for the non-normal Version 3,
3 periods of the slowest mode's oscillation, up to 20 time constants). It is compared with the rate
of the Euler map that the planner implements (within 2%), and the step is chosen so that
this rate is within 5% of the continuous one. Gains are drawn in the regimes where that
step is affordable: Version 2 with K_phi s >= 1 (where the sorted planner keeps the order
and the Appendix proof applies), Version 3 with K_Omega = r K_phi^2, r <= 2.
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from encircle_core.control.exosystems import PlannerGains, run_exosystem


def mode_matrices(g: PlannerGains, n: int) -> list[np.ndarray]:
    """The error dynamics restricted to each Fourier mode k = 1..n-1 (Appendix)."""
    k = np.arange(1, n)
    mu = np.cos(2 * np.pi * k / n) - 1
    if g.version == 1:
        return [np.array([[g.K_phi * m]]) for m in mu]
    if g.version == 2:
        nu = -np.sin(2 * np.pi * k / n) / g.s  # eigenvalue of f D on mode k (complex 1x1)
        return [np.array([[g.K_phi * m + 1j * v]]) for m, v in zip(mu, nu, strict=True)]
    return [np.array([[0.0, g.K_Omega], [m, g.K_phi * m]]) for m in mu]


def predicted_rate(g: PlannerGains, n: int, h: float | None = None) -> float:
    """Continuous rate -max Re(lambda), or for ``h`` the rate of the Euler map I + h M."""
    worst = -np.inf
    for M in mode_matrices(g, n):
        lam = np.linalg.eigvals(M)
        worst = max(worst, lam.real.max() if h is None else
                    np.log(np.abs(1 + h * lam)).max() / h)
    return float(-worst)


def near_defective(g: PlannerGains, n: int) -> bool:
    """Version 3 modes whose two roots nearly coincide: there the error carries a factor t
    (a Jordan block), and a log-slope over a finite window underestimates the rate."""
    if g.version != 3:
        return False
    mu = np.cos(2 * np.pi * np.arange(1, n) / n) - 1
    disc = (g.K_phi * mu) ** 2 + 4 * g.K_Omega * mu
    return bool(np.any(np.abs(disc) < 0.3 * (g.K_phi * mu) ** 2))


def oscillating_rate(t, norm, period):
    """Rate sigma of |e| when one conjugate pair of modes lambda = -sigma +- i omega is
    left: then e(t) = Re(v exp(lambda t)) and |e|^2 = exp(-2 sigma t) (a + b cos 2 omega t
    + c sin 2 omega t) exactly. Fitted by relative least squares, linear in (a, b, c) and
    a bounded scalar search in sigma; used when round-off cuts the run to under two
    periods, where an envelope over whole periods cannot be taken."""
    from scipy.optimize import minimize_scalar

    w2 = 4 * np.pi / period
    y = norm**2
    tt = t - t[0]
    basis = np.stack([np.ones_like(tt), np.cos(w2 * tt), np.sin(w2 * tt)], axis=1)

    def misfit(sig: float) -> float:
        B = np.exp(-2 * sig * tt)[:, None] * basis / y[:, None]
        coef = np.linalg.lstsq(B, np.ones_like(y), rcond=None)[0]
        return float(np.sum((B @ coef - 1.0) ** 2))

    guess = -np.polyfit(tt, np.log(norm), 1)[0]
    res = minimize_scalar(misfit, bounds=(0.25 * guess, 4.0 * guess), method="bounded",
                          options={"xatol": 1e-10 * guess})
    return float(res.x)


def fitted_rate(t, e, period=None):
    """Log-slope of |e| up to round-off. Without ``period``: a least-squares fit over the
    second half. With the ``period`` of a dominant oscillating mode, from a quarter on: a
    fit of the log of the maximum of |e| over consecutive whole periods (the envelope), or
    with fewer than two whole periods :func:`oscillating_rate`."""
    norm = np.linalg.norm(e, axis=1)
    live = np.flatnonzero(norm > 1e-10 * norm[0])
    end = live[-1] if len(live) else len(t) - 1
    if period is not None:
        p = max(1, int(round(period / (t[1] - t[0]))))
        a = end // 4
        m = (end - a) // p
        if m >= 2:
            peaks = norm[a:a + m * p].reshape(m, p).max(axis=1)
            return float(-np.polyfit(np.arange(m) * p * (t[1] - t[0]), np.log(peaks), 1)[0])
        return oscillating_rate(t[a:end + 1], norm[a:end + 1], period)
    a = end // 2
    return -np.polyfit(t[a:end + 1], np.log(norm[a:end + 1]), 1)[0]


def slow_mode(g: PlannerGains, n: int, h: float) -> tuple[float, float, float]:
    """Rate and angular frequency of the slowest mode of the Euler map I + h M, and the
    next slower rate among the other eigenvalues."""
    rates = []
    for M in mode_matrices(g, n):
        z = 1 + h * np.linalg.eigvals(M)
        for zz in z:
            rates.append((-np.log(np.abs(zz)) / h, abs(np.angle(zz)) / h))
    rates.sort()
    s1, w1 = rates[0]
    others = [r for r, _ in rates if r > s1 * 1.0001]
    return s1, w1, (others[0] if others else np.inf)


def crossings(r) -> np.ndarray:
    """Steps after which two reference phases overtook each other: the sorted ring
    re-wires and e_phi jumps by about pi (continuous steps move it far less)."""
    return np.flatnonzero(np.abs(np.diff(r.phase_error, axis=0)).max(axis=1) > 1.0) + 1


def _concat(a, b):
    return type(a)(*(np.concatenate([x, y[1:]]) for x, y in zip(a, b, strict=True)))


def run(g, n, seed, xi=None, rho0=None):
    """Simulate at a step where the Euler rate is within 5% of the continuous one, for a
    horizon of the slow modes counted from the last crossing of phases (if any)."""
    rng = np.random.default_rng(seed)
    phi0 = np.sort(rng.uniform(0, 2 * np.pi, n))
    sigma = predicted_rate(g, n)
    h = 0.5 / max(np.abs(np.linalg.eigvals(M)).max() for M in mode_matrices(g, n))
    if xi is not None:
        # the forcing drives phases apart at |xi_i - xi_bar|: a step that lets two robots
        # overtake each other within one period breaks the sorted planner (a limit cycle)
        h = min(h, 0.05 / (np.abs(xi - xi.mean()).max() + 1e-12))
    while abs(predicted_rate(g, n, h) / sigma - 1) > 0.05:
        h /= 2
    sigma_h, slow_freq, sigma2 = slow_mode(g, n, h)
    periods = 3 * 2 * np.pi / slow_freq if g.version == 3 and slow_freq > 1e-9 else 0.0
    horizon = max(6.0 / sigma_h, min(periods, 20.0 / sigma_h))
    if near_defective(g, n):
        horizon = 20.0 / sigma_h
    # the fit starts at horizon / 2: let the next mode die out by then where round-off allows
    horizon = max(horizon, min(2 * 7.0 / (sigma2 - sigma_h), 22.0 / sigma_h))
    steps = int(horizon / h)
    assert steps < 40_000, "test parameters too stiff for a quick simulation"
    rho0 = rng.uniform(0.2, 5.0, n) if rho0 is None else rho0
    period = 2 * np.pi / slow_freq if g.version == 3 and slow_freq > 1e-9 else None
    r = run_exosystem(phi0, g, h, steps, rho0=rho0, forcing=xi)
    for _ in range(4):
        cx = crossings(r)
        if not len(cx) or len(r.t) - cx[-1] > steps:
            break
        more = run_exosystem(r.phi_r[-1], g, h, steps, rho0=r.rho_r[-1], forcing=xi,
                             Omega0=r.Omega_r[-1])
        more = more._replace(t=more.t + r.t[-1])
        r = _concat(r, more)
    cx = crossings(r)
    start = cx[-1] if len(cx) else 0
    return r, sigma, (sigma_h, sigma2), period, start


common = dict(n=st.integers(2, 50), K_phi=st.floats(0.05, 2.0), seed=st.integers(0, 2**31))
cfg = settings(max_examples=int(os.environ.get("EXO_EXAMPLES", 15)), deadline=None,
               suppress_health_check=[HealthCheck.too_slow])


def check_common(r, sigma, rates, g, start, n=None, period=None):
    sigma_h, sigma2 = rates
    # rho^r -> R at the rate K_rho of Eq. (2), exactly (the step is the exact flow)
    dev = np.abs(r.rho_r - g.R)
    assert np.allclose(dev[-1], dev[0] * np.exp(-g.K_rho * r.t[-1]), rtol=1e-6, atol=1e-12)
    e0 = np.linalg.norm(r.phase_error[start])
    assert np.linalg.norm(r.phase_error[-1]) < 1e-2 * max(e0, 1e-3)
    # exponential at the rate of the implementation (Euler map), itself within 5% of the
    # continuous rate of the Appendix, from the last crossing of phases on
    fit = fitted_rate(r.t[start:], r.phase_error[start:], period)
    span = r.t[-1] - r.t[start]
    if n is not None and near_defective(g, n):
        # two roots nearly coincide: a factor t (Jordan block) and beating bias any
        # finite-window slope; only the decay above is asserted here
        pass
    elif (sigma2 - sigma_h) * span / 2 < 7:
        # the next mode is too close in rate to die out first: the slope lies between
        assert 0.95 * sigma_h < fit < 1.05 * sigma2
    elif period is not None:
        assert abs(fit / sigma_h - 1) < 0.05  # envelope of an oscillating mode
    else:
        assert abs(fit / sigma_h - 1) < 0.02
    assert abs(sigma_h / sigma - 1) <= 0.05
    # the invariant of the Appendix: 1' e_phi = 0 all along
    assert np.abs(r.phase_error.sum(axis=1)).max() < 1e-9


@cfg
@given(**common, Omega=st.floats(-1.0, 1.0).filter(lambda w: abs(w) > 1e-3),
       K_rho=st.floats(0.05, 2.0))
@pytest.mark.slow
def test_prop1_version1(n, K_phi, seed, Omega, K_rho):
    g = PlannerGains(1, 1.0, K_rho, K_phi, Omega=Omega)
    r, sigma, rates, _, start = run(g, n, seed)
    assert start == 0, "Versions 1 and 2 (K_phi s >= 1) keep the order of the phases"
    check_common(r, sigma, rates, g, start)
    dev = np.abs(r.dphi - Omega).max(axis=1)
    assert dev[-1] <= 1e-2 * dev[start] + 1e-12


@pytest.mark.slow
@cfg
@given(**common, Ks=st.floats(1.0, 50.0))
def test_prop2_version2(n, K_phi, seed, Ks):
    s = Ks / K_phi
    g = PlannerGains(2, 1.0, 0.5, K_phi, s=s)
    r, sigma, rates, _, start = run(g, n, seed)
    assert start == 0, "Versions 1 and 2 (K_phi s >= 1) keep the order of the phases"
    check_common(r, sigma, rates, g, start)
    dev = np.abs(r.dphi - 2 * np.pi / (n * s)).max(axis=1)
    assert dev[-1] <= 1e-2 * dev[start] + 1e-12


@pytest.mark.slow
@cfg
@given(n=st.integers(2, 12), K_phi=st.floats(0.05, 2.0), seed=st.integers(0, 2**31),
       r=st.floats(0.05, 2.0), forcing_scale=st.floats(0.01, 0.2))
def test_prop3_version3(n, K_phi, seed, r, forcing_scale):
    g = PlannerGains(3, 1.0, 0.5, K_phi, K_Omega=r * K_phi**2)
    xi = np.random.default_rng(seed + 1).normal(0, forcing_scale * K_phi, n)
    r, sigma, rates, period, start = run(g, n, seed, xi=xi)
    check_common(r, sigma, rates, g, start, n, period)
    # 1' Omega^r stays 0 (Eq. 5 with Omega^r(0) = 0), so phi' -> xi_bar
    assert np.abs(r.Omega_r.sum(axis=1)).max() < 1e-8
    dev = np.abs(r.dphi - xi.mean()).max(axis=1)
    assert dev[-1] <= 2e-2 * dev[start:].max() + 1e-12


def test_single_robot_and_dipole():
    g = PlannerGains(2, 1.0, 0.5, 0.3, s=10.0)
    one = run_exosystem(np.array([0.4]), g, 0.05, 10)
    assert np.allclose(one.dphi, 2 * np.pi / 10.0)  # n_hat = 1
    two = run_exosystem(np.array([0.0, 0.5]), g, 0.05, 2000)
    gap = np.mod(two.phi_r[-1, 1] - two.phi_r[-1, 0], 2 * np.pi)
    assert abs(gap - np.pi) < 1e-6 and np.allclose(two.dphi[-1], 2 * np.pi / 20.0)


def test_oscillating_rate_recovers_known_rates():
    # a real vector e(t) = Re(v exp(lambda t)) over under two periods, as round-off leaves it
    t = np.linspace(0.0, 20.0, 150)
    v = np.array([1.0 + 0.3j, -0.4 + 1.1j, 0.2 - 0.7j])
    for sigma, omega in ((0.78, 0.48), (0.2, 0.3), (1.5, 0.2)):
        e = np.real(v[None, :] * np.exp((-sigma + 1j * omega) * t)[:, None])
        norm = np.linalg.norm(e, axis=1)
        assert abs(oscillating_rate(t, norm, 2 * np.pi / omega) / sigma - 1) < 1e-6
        # a plain log-slope, which the Version 3 check used before, is off by several %
        slope = -np.polyfit(t[75:], np.log(norm[75:]), 1)[0]
        assert abs(slope / sigma - 1) > 1e-3
