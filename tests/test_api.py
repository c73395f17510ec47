"""The Python front door: with_gains validates, a Run round-trips through its files, the
scenario of a run is the one run, and steady-state windows never straddle an event."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import encircle_core as ec
from encircle_core.sim.metrics import steady_windows


@pytest.fixture(scope="module")
def fig4() -> ec.Scenario:
    return ec.load_scenario("paper-fig4")


@pytest.mark.parametrize("name, value", [("K_rho", 0.3), ("K_phi", 0.2), ("Omega", -0.1),
                                         ("Kp", 2.0), ("Kd", 3.0), ("xi_min", 0.01)])
def test_with_gains_sets_the_gain(fig4: ec.Scenario, name: str, value: float) -> None:
    new = fig4.with_gains(**{name: value})
    section = new.planner if ec.GAIN_NAMES[name] == "planner" else new.tracker
    assert getattr(section, name) == value
    assert getattr(fig4.planner if section is new.planner else fig4.tracker, name) != value


@pytest.mark.parametrize("gains, words", [
    ({"K_phi": -5.0}, "planner.K_phi"), ({"Kp": 0.0}, "tracker.Kp"),
    ({"K_rho": float("nan")}, "planner.K_rho"), ({"Kd": "2"}, "tracker.Kd"),
    ({"K_roh": 1.0}, "did you mean K_rho"), ({"gain": 1.0}, "unknown gain 'gain'"),
    ({"Omega": 0.0}, "Omega must be nonzero"),
])
def test_with_gains_rejects_bad_gains_in_one_line(fig4: ec.Scenario, gains: dict,
                                                  words: str) -> None:
    with pytest.raises(ec.ConfigError) as info:
        fig4.with_gains(**gains)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_version3_gains_on_a_version3_scenario(fig4: ec.Scenario) -> None:
    data = fig4.model_dump(mode="python")
    data["planner"] = {"version": 3, "R": 0.5, "K_rho": 0.1, "K_phi": 0.1, "K_Omega": 0.05,
                       "xi": {1: 0.06}}
    v3 = ec.scenario_from_dict(data).with_gains(K_Omega=0.02)
    assert v3.planner.K_Omega == 0.02 and v3.planner.xi == {1: 0.06}


def test_run_round_trip_and_scenario_as_run(fig4: ec.Scenario, tmp_path: Path) -> None:
    run = ec.simulate(fig4, duration=20.0, localization="ideal", seed=3)
    assert run.scenario.duration == 20.0 and run.scenario.seed == 3
    assert fig4.duration == 700.0
    run.save(tmp_path / "r")
    again = ec.load_run(tmp_path / "r")
    assert again.scenario == run.scenario and again.ids == run.ids
    assert again.seed == 3 and again.localization == "ideal"
    for key, arr in run.arrays.items():
        np.testing.assert_array_equal(again.arrays[key], arr)
    assert again.metrics == run.metrics


def test_load_run_of_an_empty_folder_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ec.ConfigError, match="holds no run.npz"):
        ec.load_run(tmp_path)


def test_run_ending_on_an_event_has_no_window_across_it(fig4: ec.Scenario) -> None:
    run = ec.simulate(fig4, duration=200.0, localization="ideal")
    wins = run.metrics["windows"]
    assert [w["n"] for w in wins] == [3]
    assert wins[0]["end"] < 200.0
    assert wins[0]["target_distance_max_rel_err"] < 0.02


@pytest.mark.parametrize("events", [[], [50.0], [50.0, 60.0], [100.0, 199.95], [10.0]])
def test_steady_windows_stay_between_events(events: list[float]) -> None:
    t = np.arange(0.0, 200.0 + 1e-9, 0.1)
    for ks in steady_windows(t, events, 30.0):
        lo, hi = t[ks[0]], t[ks[-1]]
        assert hi - lo <= 30.0 + 1e-9
        assert not any(lo <= e <= hi for e in events if e > t[0])


@pytest.mark.parametrize("update, words", [({"K_phi": -5}, "unknown key 'K_phi'"),
                                           ({"duration": -1.0}, "duration"),
                                           ({"dt": float("nan")}, "dt")])
def test_model_copy_with_update_validates(fig4: ec.Scenario, update: dict,
                                          words: str) -> None:
    with pytest.raises(ec.ConfigError, match=words):
        fig4.model_copy(update=update)


def test_model_copy_of_a_section_validates(fig4: ec.Scenario) -> None:
    with pytest.raises(ec.ConfigError, match="K_phi"):
        fig4.planner.model_copy(update={"K_phi": -5.0})
    assert fig4.planner.model_copy(update={"K_phi": 0.3}).K_phi == 0.3
    assert fig4.model_copy(update={"duration": 5.0}).duration == 5.0


def test_robots_may_run_their_own_planner_gains(fig4: ec.Scenario) -> None:
    data = fig4.model_dump(mode="python")
    data["robots"][0]["planner"] = {"K_phi": 0.2, "Omega": 0.07}
    sc = ec.scenario_from_dict(data)
    g = sc.robot_gains([r.id for r in sc.robots])
    assert list(g.K_phi) == [0.2, 0.1, 0.1, 0.1] and list(g.Omega) == [0.07, 0.06, 0.06, 0.06]
    assert g.K_rho == 0.1  # not given per robot: the team's scalar
    run = ec.simulate(sc, duration=30.0, localization="ideal")  # the numpy loop runs it
    same = ec.simulate(fig4, duration=30.0, localization="ideal")
    assert not np.allclose(run.arrays["ref"], same.arrays["ref"], equal_nan=True)
    for bad, words in (({"K_phi": -0.1}, "K_phi"), ({"Omega": 0.0}, "Omega must be nonzero")):
        data["robots"][0]["planner"] = bad
        with pytest.raises(ec.ConfigError, match=words):
            ec.scenario_from_dict(data)
    data["robots"][0]["planner"] = {"Omega": 0.07}
    data["planner"] = {"version": 2, "R": 0.5, "K_rho": 0.1, "K_phi": 0.1, "s": 20.0}
    with pytest.raises(ec.ConfigError, match="Version 1 only"):
        ec.scenario_from_dict(data)


def test_per_robot_gains_are_checked_like_the_team_gains(fig4: ec.Scenario) -> None:
    g = fig4.planner.gains()
    with pytest.raises(ec.ConfigError, match="positive"):
        g.per_robot(K_phi=np.array([0.1, -0.2]))
    with pytest.raises(ec.ConfigError, match="cannot be set per robot"):
        g.per_robot(R=np.array([0.5, 0.6]))


def test_a_robot_can_be_put_back_elsewhere(fig4: ec.Scenario) -> None:
    events = [{"time": 20.0, "kind": "kidnap", "robot": 2},
              {"time": 25.0, "kind": "join", "robot": 2, "pose": [0.0, -1.5, 1.0]},
              {"time": 26.0, "kind": "join", "robot": 4}]
    sc = fig4.replace(events=events, duration=30.0)
    run = ec.simulate(sc, localization="ideal")  # the numpy loop (the kernel says so)
    c = run.ids.index(2)
    k = int(np.searchsorted(run.arrays["t"], 25.0))
    np.testing.assert_allclose(run.arrays["pose"][k, c], [0.0, -1.5, 1.0], atol=0.02)
    with pytest.raises(ec.ConfigError, match="does not model joins at a new pose"):
        ec.simulate(sc, localization="ideal", engine="compiled")
    for bad, words in (([{**events[0], "pose": [0.0, 1.0, 0.0]}, *events[1:]],
                        "only a join event takes a pose"),
                       ([events[0], {**events[1], "pose": [0.05, 0.0, 0.0]}, events[2]],
                        "joins on the target")):
        with pytest.raises(ec.ConfigError, match=words):
            fig4.replace(events=bad)
