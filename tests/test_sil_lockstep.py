"""``encircle sil --lockstep``: the robots' software in OS processes over Zenoh gives the
numbers of ``ec.simulate`` bit for bit (and of the same loop in one process), because the
simulator's sensors report what the messages carry: float32 scan ranges, the odometry as
a twist over the period."""

from __future__ import annotations

import numpy as np
import pytest
from sil_support import three_robots

import encircle_core as ec
from analysis.sil.reference import run_in_process
from analysis.sil.supervisor import run_sil
from encircle_core.localization.se2 import relative_pose_rows
from encircle_core.sensing import compiled, laser
from encircle_core.sim import onboard, team
from encircle_core.sim.agent import noisy_increments

pytestmark = pytest.mark.slow
KEYS = ("pose", "active", "target", "est_polar", "ref", "cmd", "Omega_r", "hypotheses")
JOIN_AND_KIDNAP = [{"time": 1.0, "kind": "join", "robot": 4},
                   {"time": 2.0, "kind": "kidnap", "robot": 1}]


def _same(a: ec.Run, b: ec.Run) -> None:
    for k in KEYS:
        np.testing.assert_array_equal(a.arrays[k], b.arrays[k], err_msg=k)
    assert a.events == b.events


def _gap(a: ec.Run, b: ec.Run) -> float:
    """The largest difference of the positions and the estimates."""
    return max(float(np.nanmax(np.abs(a.arrays[k] - b.arrays[k]))) for k in ("pose", "est_polar"))


def test_lockstep_over_processes_equals_simulate() -> None:
    sc = three_robots(3.0)
    run = run_sil(sc)
    assert np.isfinite(run.arrays["est_polar"]).any()  # the robots localized
    assert np.abs(run.arrays["cmd"][np.isfinite(run.arrays["cmd"])]).max() > 0.01  # and drove
    _same(run, ec.simulate(sc))
    _same(run, run_in_process(sc))


def test_lockstep_with_a_join_and_a_kidnap_equals_simulate() -> None:
    sc = three_robots(3.0, JOIN_AND_KIDNAP)
    run = run_sil(sc)
    assert [e["kind"] for e in run.events] == ["join", "kidnap"]
    _same(run, ec.simulate(sc))


def test_the_loop_in_one_process_equals_simulate_over_60_s() -> None:
    """Long enough for detections and dominant hypotheses to flip (where a rounding left
    on one side only grew to millimetres)."""
    sc = three_robots(60.0)
    _same(run_in_process(sc), ec.simulate(sc))


def test_another_seed_gives_other_numbers() -> None:
    """The comparisons above can fail: the loop's numbers depend on the seed."""
    sc = three_robots(1.0)
    a, b = run_in_process(sc), run_in_process(sc.replace(seed=sc.seed + 1))
    assert np.nanmax(np.abs(a.arrays["est_polar"] - b.arrays["est_polar"])) > 1e-6


def test_without_either_rounding_in_simulate_the_runs_differ(monkeypatch) -> None:
    """The equality rests on both roundings: simulate with float64 ranges, or with the
    plain odometry reading, is no longer the wire's run (measured gaps: docs/architecture.md,
    "Software in the loop")."""
    sc = three_robots(5.0)  # the plain reading first shows in an estimate at 2.7 s
    wire = run_in_process(sc)
    with monkeypatch.context() as m:
        m.setattr(laser, "float32_ranges", lambda r: r)
        # the compiled scans' sensor model is add_noise's twin (tested bit for bit against
        # it): add_noise in its place, so the rounding taken out reaches the loop
        m.setattr(compiled, "add_noise_compiled", laser.add_noise)
        float64_ranges = ec.simulate(sc)
    with monkeypatch.context() as m:
        def plain(u, params, rng, dt):
            return noisy_increments(u, params, rng)

        def through_readings(self, carriers, before, after, dt):  # the compiled twin's path
            self.odometry(carriers, relative_pose_rows(before, after), dt)

        m.setattr(team, "odometry_readings", plain)
        m.setattr(onboard, "odometry_readings", plain)
        m.setattr(team.Team, "odometry_between", through_readings)
        plain_odometry = ec.simulate(sc)
    assert _gap(wire, float64_ranges) > 0
    assert _gap(wire, plain_odometry) > 0
    _same(wire, ec.simulate(sc))  # and with both back, the same bits
