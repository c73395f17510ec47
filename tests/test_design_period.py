"""The casadi transcription of the design (``analysis/design/model.py``) is the simulator's
control period, term by term: at random states and gains, one casadi step gives the
numpy period's (and the compiled period's) commands, exosystem step, DFL state and
unicycle motion to 1e-9, for Versions 1 and 2. The model leaves out the wheel saturation
and the xi clamp (the design keeps them inactive), so the period is evaluated here where
neither acts, which each sample checks."""

from __future__ import annotations

import numpy as np
import pytest

import encircle_core as ec
from analysis.design.model import NX, build_model
from encircle_core.control.controller import ControllerState, control_step
from encircle_core.control.dfl import TrackerGains
from encircle_core.control.exosystems import PlannerGains
from encircle_core.control.ordering import ring_neighbours
from encircle_core.control.unicycle import RobotParams, unicycle_step
from encircle_core.kernel.control import pack_params
from encircle_core.kernel.period import control_step_compiled

TOL = 1e-9
SAMPLES = 40


def _scenario(version: int) -> ec.Scenario:
    sc = ec.load_scenario("paper-fig4")
    if version == 2:
        sc = sc.replace(planner={"version": 2, "Omega": None, "s": 60.0})
    return sc


def _sample(rng: np.random.Generator, n: int, R: float, rate: float
            ) -> tuple[np.ndarray, ...]:
    """A state in ring order (phases increasing in [0, 2 pi), so that the model's fixed
    ring is the sorted one), the target's position, and the gains ``K_rho, K_phi, Kp,
    Kd``: each robot near its reference, heading and speed near the reference velocity
    (so that the period's clamp on xi stays inactive, as along a feasible design)."""
    gains = np.array([rng.uniform(0.05, 0.3), rng.uniform(0.02, 0.5), rng.uniform(0.3, 3.0),
                      rng.uniform(0.5, 4.0)])
    phi = np.sort((rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(n) / n
                   + rng.uniform(-0.3, 0.3, n)) % (2 * np.pi))
    rho = rng.uniform(0.7 * R, 1.5 * R, n)
    target = rng.uniform(-1.0, 1.0, 2)
    u = np.column_stack([np.cos(phi), np.sin(phi)])
    w = np.column_stack([-np.sin(phi), np.cos(phi)])
    xy = target + rho[:, None] * u + rng.uniform(-0.02, 0.02, (n, 2))
    velocity = (gains[0] * (R - rho))[:, None] * u + (rho * rate)[:, None] * w
    theta = np.arctan2(velocity[:, 1], velocity[:, 0]) + rng.uniform(-0.2, 0.2, n)
    xi = np.hypot(velocity[:, 0], velocity[:, 1]) * rng.uniform(0.8, 1.2, n)
    return xy, theta, xi, rho, phi, target, gains


def _model_step(model, xy, theta, xi, rho, phi, target, gains):
    """One casadi step; returns the next state ``(n, 6)`` and the path ``(n, 4)``."""
    x = np.column_stack([xy, theta, xi, rho, phi]).ravel()
    d = [0.0, target[0], target[1], 0.0, 0.0]
    x_next, path, _ = model.step(x, gains, d)
    return np.array(x_next).reshape(-1, NX), np.array(path).reshape(-1, 4)


@pytest.mark.parametrize("version", [1, 2])
def test_casadi_step_is_the_control_period_term_by_term(version):
    sc = _scenario(version)
    model = build_model(sc, sc.dt)
    n, h, pl = model.n, sc.dt, sc.planner
    half_b = 0.5 * sc.robot.wheel_base
    rng = np.random.default_rng(version)
    tracker_floor = 1e-12  # the clamp is checked inactive below, not relied on
    unlimited = RobotParams(wheel_base=sc.robot.wheel_base, max_wheel_speed=1e9)
    checked = 0
    for _ in range(SAMPLES):
        xy, theta, xi, rho, phi, target, p = _sample(rng, n, pl.R, model.rate)
        gains = PlannerGains(version=version, R=pl.R, K_rho=p[0], K_phi=p[1],
                             Omega=pl.Omega, s=pl.s)
        tracker = TrackerGains(Kp=p[2], Kd=p[3], xi_min=tracker_floor)
        state = ControllerState(rho, phi, np.zeros(n), xi)
        rel = np.column_stack([xy - target, theta])
        nb = ring_neighbours(phi)
        assert np.array_equal(nb.succ, (np.arange(n) + 1) % n)  # the model's fixed ring
        want_next, path = _model_step(model, xy, theta, xi, rho, phi, target, p)
        params = pack_params(gains, tracker, unlimited, h, n)
        for out in (control_step(state, rel, nb, np.zeros(n), gains, tracker, unlimited, h),
                    control_step_compiled(state, rel, nb, np.zeros(n), params)):
            # neither the saturation (no wheel limit here) nor the clamp acted: the model
            # has neither
            assert np.all(out.v == xi) and np.all(out.next_state.xi > tracker.xi_min)
            pose = unicycle_step(np.column_stack([xy, theta]), out.v, out.omega, h)
            got = np.column_stack([pose, out.next_state.xi, out.next_state.rho_r,
                                   out.next_state.phi_r])
            turn = got[:, 2] - want_next[:, 2]  # the period wraps theta, the model does not
            got[:, 2] -= 2 * np.pi * np.round(turn / (2 * np.pi))
            assert np.abs(got - want_next).max() <= TOL, np.abs(got - want_next).max(axis=0)
            wheels = np.column_stack([out.v + out.omega * half_b, out.v - out.omega * half_b,
                                      out.omega, out.next_state.xi])
            assert np.abs(wheels - path).max() <= TOL
        checked += 1
    assert checked == SAMPLES
