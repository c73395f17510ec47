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
    assert main(["simulate", "paper-fig4", "--localization", "ideal", "--duration", "2",
                 "--out", str(tmp_path)]) == 0
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["localization"] == "ideal" and "localization" not in info["metrics"]


def test_the_laser_is_the_default(tmp_path):
    assert main(["simulate", "paper-fig4", "--duration", "1", "--out", str(tmp_path)]) == 0
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["localization"] == "laser" and "localization" in info["metrics"]
    run = simulate(load_scenario("paper-fig4"), duration=0.5)
    assert run.localization == "laser"



def _fig4_with(tmp_path, extra: str):
    from encircle_core.sim.scenario import builtin_text

    path = tmp_path / "sc.yaml"
    path.write_text(builtin_text("paper-fig4") + extra)
    return path


def test_the_scenario_configures_the_sensing_stack():
    from encircle_core.sim.scenario import builtin_text, parse_scenario
    from encircle_core.sim.sensing_config import agent_params
    from encircle_core.sim.strategies import make_localization

    sc = parse_scenario(builtin_text("paper-fig4") + """
localization:
  laser: {period: 0.2, range_sigma: 0.02, dropout_prob: 0.05, max_range: 1.8}
  detector: {max_width: 0.1}
  odometry: {rel_xy: 0.03, bias: 0.02}
  filter: {p_detect: 0.6, registration: {gate: 12.0}, respawn_every: 5}
""")
    p = agent_params(sc.localization)
    assert p.laser.period == pytest.approx(0.2) and p.laser.range_sigma == 0.02
    assert p.laser.dropout_prob == 0.05 and p.laser.max_range == 1.8
    assert p.detector.max_width == 0.1 and p.odo_rel_xy == 0.03 and p.odo_bias == 0.02
    assert p.ekf.p_detect == 0.6 and p.registration.gate == 12.0 and p.respawn_every == 5
    assert p.odo_rel_theta == AgentParams().odo_rel_theta  # left out: the default
    assert agent_params(load_scenario("paper-fig4").localization) == AgentParams()
    loc = make_localization("laser", sc, [1, 2, 3, 4], np.random.default_rng(0))
    assert loc.scan_every == 4 and loc.agents.params == p


@pytest.mark.parametrize("extra, key", [
    ("localization: {laser: {dropout_prob: 1.5}}", "localization.laser.dropout_prob"),
    ("localization: {laser: {period: -0.1}}", "localization.laser.period"),
    ("localization: {filter: {p_detect: 1.0}}", "localization.filter.p_detect"),
    ("localization: {odometry: {bias: .nan}}", "localization.odometry.bias"),
    ("localization: {lazer: {}}", "localization.lazer"),
    ("localization: {detector: {min_width: 0.2, max_width: 0.1}}", "min_width"),
    ("world: {clutter: [{position: [1.0]}]}", "world.clutter[0].position"),
])
def test_bad_localization_values_exit_2_with_one_line(tmp_path, capsys, extra, key):
    path = _fig4_with(tmp_path, "\n" + extra + "\n")
    assert main(["simulate", str(path), "--duration", "1", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and key in err
    assert not (tmp_path / "o").exists()


def test_odometry_bias_scales_the_reading():
    from dataclasses import replace

    prm = replace(AgentParams(), odo_bias=0.1, odo_rel_xy=0.0, odo_rel_theta=0.0,
                  odo_theta_per_m=0.0)
    u = np.array([[0.01, 0.002, 0.003]])
    np.testing.assert_allclose(noisy_increments(u, prm, np.random.default_rng(0)), 1.1 * u)


def test_world_bodies_show_in_the_scans():
    """A silent marker and a false feature (a marker-sized post) are detected where they
    are; a robot-sized body without marker returns laser points."""
    from encircle_core.localization.se2 import transform
    from encircle_core.sensing.detector import detect
    from encircle_core.sensing.laser import true_ranges
    from encircle_core.sim.agent import world_bodies
    from encircle_core.sim.onboard import Agents
    from encircle_core.sim.scenario import builtin_text, parse_scenario

    sc = parse_scenario(builtin_text("paper-fig4") + """
world:
  clutter: [{position: [0.0, 1.0], marker: false}, {position: [1.0, 0.0], marker: true,
             heading: 3.14159}]
  false_features: [{position: [-1.0, 0.0]}]
""")
    b = world_bodies(sc)
    assert b.silent_markers.shape == (1, 3) and b.posts.shape == (2, 2)
    assert b.post_sides.tolist() == [sc.robot.body_diameter, AgentParams().marker.width]
    agents = Agents(AgentParams(), np.random.default_rng(0), b)
    prm = AgentParams()
    marker = b.silent_markers[0, :2] - prm.marker.offset * np.array([1.0, 0.0])

    def seen(robot):
        robot = np.array([robot])
        r = true_ranges(robot, agents._scene(robot), prm.laser)
        return r[0], transform(robot[0], detect(r, prm.laser, prm.detector)[0].points)

    def near(pts, p, tol=0.03):
        return len(pts) > 0 and np.min(np.linalg.norm(pts - p, axis=1)) < tol

    _, found = seen([0.2, 0.0, 0.0])
    assert near(found, marker)                      # the silent marker, ahead
    _, found = seen([-0.2, 0.0, np.pi])
    assert near(found, np.array([-1.0, 0.0]), 0.07)  # the false feature (its face)
    r, _ = seen([0.0, 0.5, np.pi / 2])
    assert np.isfinite(r).any()                     # the body returns points
    r_empty = true_ranges(np.array([[0.0, 0.5, np.pi / 2]]),
                          Agents(prm, np.random.default_rng(0))._scene(
                              np.array([[0.0, 0.5, np.pi / 2]])), prm.laser)
    assert not np.isfinite(r_empty).any()           # and nothing else is there
