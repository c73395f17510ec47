"""Settle times of a run (analysis.design.settle) and the design figures."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import encircle_core as ec
from analysis.design import (
    peak_wheel_speed,
    plot_formation_errors,
    plot_pole_map,
    plot_wheel_speeds,
    settle_times,
)
from analysis.design.settle import formation_errors


@pytest.fixture(scope="module")
def run60():
    return ec.simulate(ec.load_scenario("paper-fig4"), duration=60.0, localization="ideal")


def test_settle_time_is_the_last_exit_from_the_band(run60):
    st = settle_times(run60)
    assert st["n"] == 3 and st["settle_time"] == max(st["per_quantity"].values())
    err = formation_errors(run60)
    t = err["t"]
    k = int(np.searchsorted(t, st["settle_time"]))
    worst = np.nanmax(np.vstack([err[q] for q in st["per_quantity"]]), axis=0)
    assert np.all(worst[k:] <= 0.02) and worst[k - 1] > 0.02
    # a wider band settles sooner, a narrower one later
    assert settle_times(run60, 0.2)["settle_time"] < st["settle_time"]
    assert settle_times(run60, 0.005)["settle_time"] > st["settle_time"]


def test_a_late_excursion_delays_the_settle_time(run60):
    """A robot pushed 5 cm outwards at t = 50 s: the radius leaves the band there."""
    bad = copy.copy(run60)
    bad.arrays = {k: v.copy() for k, v in run60.arrays.items()}
    k = int(np.searchsorted(bad.arrays["t"], 50.0))
    bad.arrays["pose"][k, 0, :2] *= 1.1
    st = settle_times(bad)
    assert st["per_quantity"]["radius"] > 50.0 and st["settle_time"] > 50.0
    bad.arrays["pose"][-1, 0, :2] *= 1.1  # out of the band at the last sample: never
    assert settle_times(bad)["settle_time"] is None


def test_settle_stops_at_the_first_event():
    run = ec.simulate(ec.load_scenario("paper-fig4"), duration=205.0, localization="ideal")
    st = settle_times(run)
    assert st["n"] == 3 and st["horizon"] < 200.0  # the join at 200 s is not counted
    with pytest.raises(ec.ConfigError, match="band"):
        settle_times(run, 1.5)


def test_peak_wheel_speed_from_the_commands(run60):
    cmd = run60.arrays["cmd"]
    b = run60.scenario.robot.wheel_base
    want = np.nanmax(np.abs(cmd[..., 0]) + np.abs(cmd[..., 1]) * b / 2)
    assert peak_wheel_speed(run60) == pytest.approx(want)


@pytest.mark.slow
def test_design_figures_are_written(run60, tmp_path):
    sc = run60.scenario
    runs = {"hand-picked": run60,
            "designed": ec.simulate(sc.with_gains(K_rho=0.3, K_phi=0.2), duration=60.0,
                                    localization="ideal")}
    paths = [plot_formation_errors(runs, tmp_path / "err.png"),
             plot_wheel_speeds(runs, tmp_path / "wheel.png"),
             plot_pole_map(sc, {"hand-picked": {}, "designed": {"K_phi": 0.2}},
                           tmp_path / "poles.png")]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
