"""Gain design (`encircle design`, analysis.design): the transcription is the simulator's
loop, the designed gains settle sooner than the hand-picked ones in simulation with the
wheel limit kept, and bad input or a non-converging solver gets one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

import encircle_core as ec
from analysis.cli import main
from analysis.design import load_gains, peak_wheel_speed, settle_times
from analysis.design.model import NX, build_model, data_rows, initial_state
from analysis.design.optimize import DesignOptions, _kphi_bounds, design_gains, rollout
from encircle_core.sim.scenario import builtin_text


@pytest.fixture(scope="module")
def fig4():
    return ec.load_scenario("paper-fig4")


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """`encircle design paper-fig4 --quick` run once for the module."""
    out = tmp_path_factory.mktemp("design") / "gains.json"
    assert main(["design", "paper-fig4", "--quick", "--out", str(out)]) == 0
    return out


def _one_line_error(capsys, argv, status=2):
    assert main(argv) == status
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


def test_transcription_is_the_simulated_loop(fig4):
    """The casadi step reproduces `ec.simulate` (ideal) to round-off over 30 s, for the
    hand-picked gains and for others; a wrong gain in the model makes it differ."""
    steps = 600
    for gains in ({}, {"K_rho": 0.25, "K_phi": 0.2, "Kp": 0.8, "Kd": 1.2}):
        sc = fig4.with_gains(**gains)
        model = build_model(sc, sc.dt)
        p = np.array([sc.planner.K_rho, sc.planner.K_phi, sc.tracker.Kp, sc.tracker.Kd])
        roll = rollout(sc, model, p, steps)
        run = ec.simulate(sc, duration=steps * sc.dt, localization="ideal")
        k = np.arange(0, steps + 1, sc.record_every)
        for i, c in enumerate(model.order):
            got = roll["x"][NX * i:NX * i + 2, k].T
            assert np.max(np.abs(got - run.arrays["pose"][:, c, :2])) < 1e-9
        wrong = rollout(sc, model, p * np.array([1, 1, 1.01, 1]), steps)
        assert np.max(np.abs(wrong["x"] - roll["x"])) > 1e-6


def test_initial_state_starts_where_the_simulator_does(fig4):
    model = build_model(fig4, fig4.dt)
    p = [fig4.planner.K_rho, fig4.planner.K_phi, fig4.tracker.Kp, fig4.tracker.Kd]
    x0 = np.array(initial_state(fig4, model, p)).ravel()
    run = ec.simulate(fig4, duration=1.0, localization="ideal")
    v0 = run.arrays["cmd"][0, model.order, 0]
    assert np.allclose(x0[3::NX], v0, atol=1e-12)  # xi(0) = commanded speed at t = 0
    assert data_rows(fig4, 0.05, 3).shape == (5, 3)


def test_design_file_and_solver_report(designed, fig4):
    data = json.loads(designed.read_text())
    assert set(data) >= {"gains", "objective", "predicted", "solver"}
    assert set(data["gains"]) == {"K_rho", "K_phi", "Kp", "Kd"}
    s = data["solver"]
    assert s["name"] == "ipopt" and s["success"]
    assert s["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert s["iterations"] > 0
    assert data["objective"] < data["objective_start"]
    assert data["predicted"]["peak_wheel_speed"] <= fig4.robot.max_wheel_speed
    assert load_gains(designed) == data["gains"]
    # the sampled-data condition of proofs holds with the designed K_phi (Version 1, n <= 4)
    assert data["gains"]["K_phi"] * fig4.dt < 2 / 2.0


def test_designed_gains_settle_sooner_ideal(designed, fig4):
    """Ideal localization, up to the first event (200 s): 2% band of every quantity."""
    gains = load_gains(designed)
    hand = ec.simulate(fig4, duration=200.0, localization="ideal")
    new = ec.simulate(fig4.with_gains(**gains), duration=200.0, localization="ideal")
    st_hand, st_new = settle_times(hand), settle_times(new)
    assert st_hand["settle_time"] is not None and st_new["settle_time"] is not None
    assert st_new["settle_time"] < 0.6 * st_hand["settle_time"], (st_new, st_hand)
    assert peak_wheel_speed(new) <= fig4.robot.max_wheel_speed + 1e-12
    # the prediction of the model (coarse grid) is what the simulation does, within 2 s
    predicted = json.loads(designed.read_text())["predicted"]["settle_time"]
    assert abs(predicted - st_new["settle_time"]) < 2.0


def test_simulate_applies_gains_file(designed, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "paper-fig4", "--localization", "ideal", "--duration", "2",
                 "--gains", str(designed), "--out", str(out)]) == 0
    capsys.readouterr()
    info = json.loads((out / "run.json").read_text())
    gains = load_gains(designed)
    assert info["scenario"]["planner"]["K_phi"] == gains["K_phi"]
    assert info["scenario"]["tracker"]["Kp"] == gains["Kp"]


@pytest.mark.slow
def test_designed_gains_settle_sooner_laser(designed, fig4):
    """Laser localization in the loop, the first 60 s only (the laser loop is slow).

    The Must-hold quantities (the 2% bands of R and of 2 R sin(pi/n)) and the phase gaps
    settle sooner with the designed gains (measured with seed 1: radius 43.8 s against
    19.3 s). The angular speed is not asserted here: with the laser its error (central
    differences over 0.1 s of the true phase) hovers around 1% and its isolated spikes
    above 2% decide its settle time (over 200 s: 197.7 s hand-picked, 170.4 s designed).
    """
    gains = load_gains(designed)
    hand = ec.simulate(fig4, duration=60.0, localization="laser", seed=1)
    new = ec.simulate(fig4.with_gains(**gains), duration=60.0, localization="laser", seed=1)
    st_hand, st_new = settle_times(hand)["per_quantity"], settle_times(new)["per_quantity"]
    for q in ("radius", "spacing", "phase"):
        assert st_new[q] is not None, q
        assert st_hand[q] is None or st_new[q] < st_hand[q], (q, st_new, st_hand)
    assert peak_wheel_speed(new) <= fig4.robot.max_wheel_speed + 1e-12


@pytest.mark.slow
def test_design_bad_input_one_line(capsys, tmp_path):
    out = str(tmp_path / "g.json")
    assert "unknown scenario" in _one_line_error(capsys, ["design", "nope", "--out", out])
    _one_line_error(capsys, ["design", "paper-fig4", "--horizon", "-1", "--out", out])
    _one_line_error(capsys, ["design", "paper-fig4", "--horizon", "500", "--out", out])
    _one_line_error(capsys, ["design", "paper-fig4", "--max-iter", "0", "--out", out])
    _one_line_error(capsys, ["design", "paper-fig4", "--max-turn-rate", "nan", "--out", out])
    v3 = tmp_path / "v3.yaml"
    yaml_text = builtin_text("paper-fig4").replace(
        "  version: 1\n", "  version: 3\n  K_Omega: 0.01\n  xi: {1: 0.05}\n")
    v3.write_text(yaml_text)
    assert "Version 3" in _one_line_error(capsys, ["design", str(v3), "--out", out])
    assert "reference_only" in _one_line_error(capsys, ["design", "paper-fig3", "--out", out])
    assert not (tmp_path / "g.json").exists()


@pytest.mark.slow
def test_design_not_converging_exit_1(capsys, tmp_path):
    out = tmp_path / "g.json"
    err = _one_line_error(capsys, ["design", "paper-fig4", "--quick", "--max-iter", "2",
                                   "--quiet", "--out", str(out)], status=1)
    assert "did not converge" in err and "Maximum_Iterations_Exceeded" in err
    assert not out.exists()


def test_design_options_rejected(fig4):
    with pytest.raises(ec.ConfigError, match="interval"):
        design_gains(fig4, DesignOptions(h=0.3, interval=1.0))
    with pytest.raises(ec.ConfigError, match="unknown design gain"):
        design_gains(fig4, DesignOptions(bounds={"K_roh": (0.1, 1.0)}))
    with pytest.raises(ec.ConfigError, match="objective"):
        design_gains(fig4, DesignOptions(objective="fastest"))


@pytest.mark.parametrize("content, needle", [
    (None, "does not exist"),
    ("{not json", "not valid JSON"),
    ('{"K_phi": 0.2}', "no non-empty \"gains\""),
    ('{"gains": {"K_roh": 0.2}}', "unknown gain 'K_roh'"),
    ('{"gains": {"K_phi": -0.2}}', "K_phi must be a positive"),
    ('{"gains": {"Kp": NaN}}', "Kp must be a positive"),
    ('{"gains": {"Kd": "2"}}', "Kd must be a positive"),
    ('{"gains": {"Omega": 0}}', "Omega must be a finite nonzero"),
])
def test_simulate_gains_bad_file_one_line(capsys, tmp_path, content, needle):
    path = tmp_path / "gains.json"
    if content is not None:
        path.write_text(content)
    err = _one_line_error(capsys, ["simulate", "paper-fig4", "--localization", "ideal",
                                   "--duration", "1", "--gains", str(path),
                                   "--out", str(tmp_path / "run")])
    assert needle in err
    assert not (tmp_path / "run").exists()


def test_sampled_data_condition_from_proofs_bounds_K_phi(fig4):
    """At a coarse dt the sampled-data bound K_phi dt < 2 / m_max (proofs) is the upper
    bound of K_phi, for the largest m_max of the team sizes the scenario goes through."""
    from proofs.lyapunov.sampled import a_max_closed_form

    sc = fig4.replace(dt=0.5)
    lo, hi, notes = _kphi_bounds(sc, 0.01, 5.0)
    assert hi * 0.5 == pytest.approx(min(a_max_closed_form(1, n) for n in (2, 3, 4)),
                                     rel=1e-5)
    assert hi * 0.5 == pytest.approx(1.0, rel=1e-5)  # m_max = 2 for n = 2 and 4
    assert any("n=4" in x for x in notes)
    assert _kphi_bounds(fig4, 0.01, 5.0)[1] == 5.0  # at dt = 0.05 the bound is 20 1/s


@pytest.mark.slow
def test_version2_design_keeps_K_phi_s_at_least_one(fig4):
    """Version 2 (s fixed so that 2 pi / (n s) = 0.06 rad/s for n = 3): converges on a
    short coarse horizon with K_phi s >= 1."""
    data = fig4.model_dump(mode="python")
    data["planner"].update(version=2, Omega=None, s=2 * np.pi / (3 * 0.06))
    sc = ec.scenario_from_dict(data)
    res = design_gains(sc, DesignOptions(h=0.2, interval=2.0, horizon=40.0))
    assert res.solver["success"]
    assert res.gains["K_phi"] * sc.planner.s >= 1 - 1e-9
    assert "K_phi s >= 1 (phase order kept)" in res.solver["conditions"]
    assert res.objective < res.objective_start
