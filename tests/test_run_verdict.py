"""The verdict a run carries (run.json ``verdict``): per steady-state window, each Fig. 5
quantity against its tolerance, an overall pass, and warnings that name the robot that
kept a formation from forming and why; run.json ``units`` for every array."""

import json

import numpy as np
import pytest

import encircle_core as ec
from encircle_core.sim.metrics_verdict import TOLERANCES, parse_tolerances
from encircle_core.sim.runfile import array_units
from encircle_core.sim.scenario import scenario_from_dict


@pytest.fixture(scope="module")
def fig4_ideal():
    return ec.simulate(ec.load_scenario("paper-fig4"), localization="ideal")


def test_paper_fig4_ideal_passes_every_window_with_its_expected_values(fig4_ideal):
    v = fig4_ideal.verdict
    assert v["pass"] is True and v["tolerances"] == TOLERANCES["ideal"]
    assert [w["n"] for w in v["windows"]] == [3, 4, 3, 2]
    for w, m in zip(v["windows"], fig4_ideal.metrics["windows"], strict=True):
        assert w["pass"] and (w["start"], w["end"]) == (m["start"], m["end"])
        q = w["quantities"]
        assert q["target_distance"]["expected"] == 0.5 and q["target_distance"]["unit"] == "m"
        assert q["consecutive_distance"]["expected"] == pytest.approx(np.sin(np.pi / w["n"]))
        assert q["angular_speed"] == {"expected": 0.06, "unit": "rad/s", "tolerance": 0.02,
                                      "max_rel_err": m["angular_speed_max_rel_err"],
                                      "pass": True}
    assert v["warnings"] == []


def test_a_tolerance_below_the_measured_error_fails_that_window(fig4_ideal):
    worst = fig4_ideal.verdict["windows"][1]["quantities"]["target_distance"]["max_rel_err"]
    assert worst > 0
    v = fig4_ideal.judge({"target_distance": worst / 2})
    assert [w["pass"] for w in v["windows"]] == [True, False, True, True]
    assert v["pass"] is False and v["tolerances"]["target_distance"] == worst / 2
    assert len(v["warnings"]) == 1 and "t 280-310 s, n=4" in v["warnings"][0]
    fig4_ideal.judge()  # the module's other tests see the defaults


def test_a_robot_that_runs_away_is_named():
    # dt = 0.5 s is inside the linear sampled-data bound (2 s) but robot 2's start
    # transient, wheel-saturated, carries it away from the target
    run = ec.simulate(ec.load_scenario("paper-fig4").replace(dt=0.5), localization="ideal")
    v = run.verdict
    assert v["pass"] is False and [w["pass"] for w in v["windows"]] == [False, False, True, True]
    assert all("robot 2's distance to the target is off by" in s for s in v["warnings"])


def _two_robot_laser(far: float) -> ec.Scenario:
    return scenario_from_dict({
        "name": "far", "duration": 3.0, "planner": {"R": 0.5, "K_rho": 0.1, "K_phi": 0.1,
                                                     "Omega": 0.06},
        "robots": [{"id": 1, "pose": [1.0, 0.0, np.pi]}, {"id": 2, "pose": [0.0, far, 0.0]}]})


def test_a_robot_that_never_gets_a_fix_is_named_with_the_reason():
    run = ec.simulate(_two_robot_laser(3.0), localization="laser")
    first = run.metrics["localization"]["first_estimate_time"]
    assert first["1"] is not None and first["2"] is None
    v = run.verdict
    assert v["pass"] is False
    assert v["warnings"][0] == ("robot 2 never got a fix: the target never came within its "
                                "laser's 2 m (closest 3.00 m)")
    assert not any("robot 1 never" in s for s in v["warnings"])


def test_a_run_without_a_steady_state_window_does_not_pass():
    run = ec.simulate(ec.load_scenario("paper-fig4"), localization="ideal", duration=10.0)
    assert run.verdict["windows"] == [] and run.verdict["pass"] is False
    assert run.verdict["warnings"] == ["no steady-state window to judge: no stretch between "
                                       "events (or after the last) lasts 30 s"]


def test_the_laser_loop_is_judged_with_the_laser_tolerances():
    run = ec.simulate(_two_robot_laser(3.0), localization="laser")
    assert run.verdict["tolerances"] == TOLERANCES["laser"]
    assert TOLERANCES["laser"]["angular_speed"] > TOLERANCES["ideal"]["angular_speed"]


def test_tolerances_parse_one_for_all_or_per_quantity():
    assert parse_tolerances("0.03") == dict.fromkeys(TOLERANCES["ideal"], 0.03)
    assert parse_tolerances("angular_speed=0.2, target_distance=0.05") == {
        "angular_speed": 0.2, "target_distance": 0.05}
    with pytest.raises(ec.ConfigError) as exc:
        parse_tolerances("speed=0.1,target_distance=x,angular_speed=1.5")
    lines = str(exc.value).splitlines()
    assert len(lines) == 3
    assert "unknown quantity 'speed'" in lines[0] and "'x' is not a number" in lines[1]
    assert "(0, 1), not 1.5" in lines[2]


def test_run_json_carries_the_verdict_and_a_unit_for_every_array(fig4_ideal, tmp_path):
    _, js = fig4_ideal.save(tmp_path)
    info = json.loads(js.read_text())
    assert info["verdict"] == json.loads(json.dumps(fig4_ideal.verdict))
    assert set(info["units"]) == set(info["arrays"]) == set(fig4_ideal.arrays)
    assert info["units"]["t"] == "s" and info["units"]["cmd"] == "m/s, rad/s"
    assert ec.load_run(tmp_path).verdict == info["verdict"]


def test_an_array_without_a_unit_is_refused_by_name():
    with pytest.raises(KeyError, match="no unit for the run array.s. speed_x"):
        array_units({"t": np.zeros(2), "speed_x": np.zeros(2)})
