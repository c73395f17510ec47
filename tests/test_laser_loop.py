"""The laser loop: `encircle simulate paper-fig4 --localization laser` (shortened) with the
real sensor, detector and mutual localizer on board converges to the paper's circle, each
robot's own estimate of (rho, phi) is close to the truth, runs repeat for a seed, and a
robot without an estimate stands still with NaN in ``est_polar``."""

import json

import numpy as np
import pytest

from analysis.cli import main
from encircle_core.sim.agent import AgentParams, noisy_increments
from encircle_core.sim.estimation_metrics import estimation_errors
from encircle_core.sim.metrics import formation_series
from encircle_core.sim.runfile import read_run
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate

R = 0.5
DURATION = 100.0


@pytest.fixture(scope="module")
def laser_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("laser")
    assert main(["simulate", "paper-fig4", "--localization", "laser", "--duration",
                 str(DURATION), "--out", str(out)]) == 0
    return read_run(out)


def test_formation_converges_with_laser_localization(laser_run):
    a, _ = laser_run
    s = formation_series(a["t"], a["pose"], a["active"], a["target"])
    last = a["t"] >= DURATION - 20.0
    on = a["active"][-1]
    assert on.sum() == 3
    rho = s["rho"][last][:, on]
    gap = s["gap_dist"][last][:, on]
    assert np.max(np.abs(rho - R)) / R < 0.05
    want = 2 * R * np.sin(np.pi / 3)
    assert np.max(np.abs(gap - want)) / want < 0.10


def test_estimates_are_close_to_the_truth_once_settled(laser_run):
    """After 30 s: at least 99 % of the estimates within 3 cm and 3 deg (a wrong hypothesis
    may dominate for a scan or two when a marker is hidden), all of them over the last
    20 s, and the typical error is millimetric."""
    a, _ = laser_run
    e_rho, e_phi = estimation_errors(a)
    settled = a["t"] >= 30.0  # the first registrations may be wrong until motion tells
    has = np.isfinite(e_rho[settled])
    assert has[:, a["active"][-1]].all()
    ok = (np.abs(e_rho[settled]) < 0.03) & (np.abs(e_phi[settled]) < np.deg2rad(3.0))
    assert ok[has].mean() >= 0.99
    assert np.nanmedian(np.abs(e_rho[settled])) < 0.005
    assert np.nanmedian(np.abs(e_phi[settled])) < np.deg2rad(0.5)
    last = a["t"] >= DURATION - 20.0
    assert np.nanmax(np.abs(e_rho[last])) < 0.03
    assert np.nanmax(np.abs(e_phi[last])) < np.deg2rad(3.0)


def test_run_json_records_mode_and_localization_metrics(laser_run):
    _, info = laser_run
    assert info["localization"] == "laser"
    loc = info["metrics"]["localization"]
    assert loc["mode"] == "laser" and loc["windows"]
    last = loc["windows"][-1]
    assert last["rho_max_abs_err"] < 0.03 and last["phi_max_abs_err"] < np.deg2rad(3.0)
    assert loc["first_estimate_time"]["4"] is None  # robot 4 joins at 200 s


def test_no_estimate_means_nan_and_standing_still(laser_run):
    a, _ = laser_run
    has = np.isfinite(a["est_polar"][..., 0])
    assert not has[~a["active"]].any()
    for c in range(a["active"].shape[1]):
        k = np.flatnonzero(has[:, c])
        if len(k) == 0:
            continue
        before = a["active"][:k[0], c]
        assert np.all(np.isnan(a["est_polar"][:k[0], c]))
        assert np.all(a["cmd"][:k[0], c][before] == 0.0)
        assert np.all(has[k[0]:, c] | ~a["active"][k[0]:, c])  # keeps an estimate
    # robot 2's marker starts outside the target's field of view: it waits
    assert not has[0, 1] and has[0, 0]
    assert np.all(a["pose"][1, 1] == a["pose"][0, 1])


def test_same_seed_same_run_other_seed_other_run():
    sc = load_scenario("paper-fig4")
    a = simulate(sc, localization="laser", duration=3.0, seed=7).arrays
    b = simulate(sc, localization="laser", duration=3.0, seed=7).arrays
    c = simulate(sc, localization="laser", duration=3.0, seed=8).arrays
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["pose"], c["pose"], equal_nan=True)


def test_odometry_noise_grows_with_distance_and_vanishes_at_rest():
    prm = AgentParams()
    u = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.1, 0.0, 0.0]] * 2000)
    z = noisy_increments(u, prm, np.random.default_rng(0)) - u
    assert np.all(z[0::3] == 0.0)
    s_small, s_big = z[1::3, 0].std(), z[2::3, 0].std()
    assert s_small == pytest.approx(0.01 * prm.odo_rel_xy, rel=0.1)
    assert s_big == pytest.approx(0.1 * prm.odo_rel_xy, rel=0.1)


def test_run_json_of_ideal_mode_is_unchanged(tmp_path):
    assert main(["simulate", "paper-fig4", "--duration", "2", "--out", str(tmp_path)]) == 0
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["localization"] == "ideal" and "localization" not in info["metrics"]
