"""Numerical edge cases of the loop: a robot on the circle with zero reference speed, rho
near 0, coincident phases, n = 1 and n = 2, and the target between two robots (occlusion
in the laser loop). Each run must stay finite and end in the formation the paper expects
(radius R, phases evenly spread, angular speed Omega)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from encircle_core.control.exosystems import planner_rates
from encircle_core.control.flatness import flat_map
from encircle_core.control.geometry import polar_of_pose, wrap_angle
from encircle_core.control.ordering import ring_neighbours
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import scenario_from_dict
from encircle_core.sim.simulate import simulate

R, K_PHI, OMEGA = 0.5, 0.1, 0.06


def scenario(poses, duration=200.0, **extra):
    data = {"name": "edge", "duration": duration,
            "planner": {"version": 1, "R": R, "K_rho": 0.1, "K_phi": K_PHI, "Omega": OMEGA},
            "robots": [{"id": k + 1, "pose": list(p)} for k, p in enumerate(poses)]}
    data.update(extra)
    return scenario_from_dict(data)


def final_formation(run, last=20.0):
    """Over the last ``last`` seconds: max |rho - R| / R, max phase-gap error (rad) from
    2 pi / n, and max |angular speed - Omega| / Omega."""
    a = run.arrays
    sel = a["t"] >= a["t"][-1] - last
    pose = a["pose"][sel]
    assert np.isfinite(pose).all() and np.isfinite(a["cmd"][sel]).all()
    polar = polar_of_pose(pose.reshape(-1, 3)).reshape(pose.shape)
    rho_err = np.max(np.abs(polar[..., 0] - R)) / R
    n = pose.shape[1]
    phi = np.sort(np.mod(polar[..., 2], 2 * np.pi), axis=1)
    gaps = np.diff(np.concatenate([phi, phi[:, :1] + 2 * np.pi], axis=1), axis=1)
    gap_err = np.max(np.abs(gaps - 2 * np.pi / n))
    unwrapped = np.unwrap(polar[..., 2], axis=0)
    rate = (unwrapped[-1] - unwrapped[0]) / (a["t"][sel][-1] - a["t"][sel][0])
    return rho_err, gap_err, np.max(np.abs(rate - OMEGA)) / OMEGA


def test_robot_on_the_circle_with_zero_reference_speed():
    """n = 2, Version 1: robot 1 on the circle with gap a = pi - Omega / K_phi ahead has
    phi' = Omega + K_phi (a - pi) = 0 and rho' = 0, so v^r = 0 (the DFL's singular set);
    xi starts at xi_min, the run stays finite and reaches the antipodal splay."""
    a = math.pi - OMEGA / K_PHI
    poses = [(R, 0.0, math.pi / 2), (R * math.cos(a), R * math.sin(a), 0.0)]
    sc = scenario(poses)
    phases = polar_of_pose(np.array(poses))[:, 2]
    rates = planner_rates(np.full(2, R), ring_neighbours(phases), np.zeros(2), np.zeros(2),
                          sc.planner.gains)
    ref = flat_map(np.full(2, R), rates.drho, rates.ddrho, phases, rates.dphi, rates.ddphi)
    assert abs(ref.v[0]) < 1e-12 and ref.v[1] > 0.05  # the case is what it claims
    rho_err, gap_err, rate_err = final_formation(simulate(sc, localization="ideal"))
    assert rho_err < 0.01 and gap_err < 0.01 and rate_err < 0.01


def test_flat_map_near_rho_zero_is_finite():
    """rho -> 0 in Eq. (2)'s flat map: v^r -> |rho'|, gamma^r -> the radial direction."""
    for rho in (1e-3, 1e-9, 1e-15):
        drho, ddrho = 0.1 * (R - rho), -0.01 * (R - rho)
        ref = flat_map(np.array([rho]), np.array([drho]), np.array([ddrho]), np.zeros(1),
                       np.array([OMEGA]), np.zeros(1))
        assert np.isfinite([ref.v, ref.gamma, ref.omega, ref.theta]).all()
        assert ref.v[0] == pytest.approx(drho, rel=1e-6)
        # moving straight away from it: gamma^r = pi - atan(rho Omega / rho')
        assert abs(abs(ref.gamma[0]) - math.pi) == pytest.approx(rho * OMEGA / drho, rel=1e-3)


def test_robot_near_the_target_spirals_out():
    """A robot 2 mm from the target (tiny body): rho -> 0 at the start, finite run."""
    sc = scenario([(0.002, 0.0, 0.0)], duration=150.0, robot={"body_diameter": 0.001})
    rho_err, _, rate_err = final_formation(simulate(sc, localization="ideal"))
    assert rho_err < 0.01 and rate_err < 0.01


def test_robot_on_the_target_is_refused():
    with pytest.raises(ConfigError, match="on the target"):
        scenario([(0.0, 0.0, 0.0)])


def test_coincident_phases_separate():
    """Three robots on one ray (phase 0): ties broken by index, then the splay state."""
    poses = [(0.8, 0.0, 0.0), (1.2, 0.0, 0.0), (1.6, 0.0, 0.0)]
    assert len(set(polar_of_pose(np.array(poses))[:, 2])) == 1
    run = simulate(scenario(poses, duration=250.0), localization="ideal")
    rho_err, gap_err, rate_err = final_formation(run)
    assert rho_err < 0.01 and gap_err < 0.01 and rate_err < 0.01


def test_single_robot_circles_at_omega():
    run = simulate(scenario([(1.2, 0.4, 2.5)]), localization="ideal")
    rho_err, gap_err, rate_err = final_formation(run)
    assert rho_err < 0.01 and gap_err < 1e-9 and rate_err < 0.01


def test_two_robots_end_antipodal():
    """n = 2: the phases end pi apart, not merely at distance 2R (which the distance alone
    would also allow at the wrong radius)."""
    run = simulate(scenario([(1.2, 0.4, 2.5), (-0.6, 1.1, -0.3)]), localization="ideal")
    rho_err, gap_err, rate_err = final_formation(run)
    assert rho_err < 0.01 and gap_err < 0.01 and rate_err < 0.01
    phi = polar_of_pose(run.arrays["pose"][-1])[:, 2]
    assert abs(abs(wrap_angle(phi[0] - phi[1])) - math.pi) < 0.01


@pytest.mark.slow
def test_target_between_two_robots_laser_loop():
    """Robots at (+-1, 0) facing the target between them: each one's view of the other is
    blocked by the target's body. Both still localize (through the target, which sees
    both markers face-on) and the run stays finite.

    (Measured, not asserted: with both robots heading tangentially, i.e. their markers
    edge-on to the target, neither localizes within 30 s, occluded or not.)"""
    sc = scenario([(1.0, 0.0, math.pi), (-1.0, 0.0, 0.0)], duration=60.0)
    run = simulate(sc, localization="laser", seed=1)
    a = run.arrays
    fixed = np.isfinite(a["est_polar"][..., 0])
    assert fixed[-1].all()  # both have an estimate at the end
    after = fixed.all(axis=1)
    est, true = a["est_polar"][after], polar_of_pose(a["pose"][after].reshape(-1, 3))
    err = np.abs(est[..., 0].ravel() - true[:, 0])
    assert np.median(err) < 0.02
    assert np.isfinite(a["pose"]).all()
