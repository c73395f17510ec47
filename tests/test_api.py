"""The Python front door: with_gains validates, a Run round-trips through its files, the
scenario of a run is the one run, and steady-state windows never straddle an event; its
edges: names and paths for simulate, one-line errors for arguments of a wrong type,
SimulationError, planner parameters in with_gains, partial replace, short reprs, "did you
mean" for scenario names, gains as data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import encircle_core as ec
from encircle_core.sim.builtin import builtin_text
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
    assert v3.planner.K_Omega == 0.02 and v3.planner.forcing == {1: 0.06}  # xi: the older key


@pytest.mark.slow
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
    g = fig4.planner.gains
    with pytest.raises(ec.ConfigError, match="K_phi: input should be greater than 0"):
        g.per_robot(K_phi=np.array([0.1, -0.2]))
    with pytest.raises(ec.ConfigError, match="cannot be set per robot"):
        g.per_robot(R=np.array([0.5, 0.6]))


def test_a_robot_can_be_put_back_elsewhere(fig4: ec.Scenario) -> None:
    events = [{"time": 20.0, "kind": "kidnap", "robot": 2},
              {"time": 25.0, "kind": "join", "robot": 2, "pose": [0.0, -1.5, 1.0]},
              {"time": 26.0, "kind": "join", "robot": 4}]
    sc = fig4.replace(events=events, duration=30.0)
    run = ec.simulate(sc, localization="ideal")  # compiled, the join at its pose included
    c = run.ids.index(2)
    k = int(np.searchsorted(run.arrays["t"], 25.0))
    np.testing.assert_allclose(run.arrays["pose"][k, c], [0.0, -1.5, 1.0], atol=0.02)
    ref = ec.simulate(sc, localization="ideal", backend="reference")
    np.testing.assert_allclose(run.arrays["pose"], ref.arrays["pose"], atol=1e-9, rtol=0)
    for bad, words in (([{**events[0], "pose": [0.0, 1.0, 0.0]}, *events[1:]],
                        "only a join event takes a pose"),
                       ([events[0], {**events[1], "pose": [0.05, 0.0, 0.0]}, events[2]],
                        "joins on the target")):
        with pytest.raises(ec.ConfigError, match=words):
            fig4.replace(events=bad)


def test_simulate_takes_a_scenario_name_or_path(fig4: ec.Scenario, tmp_path: Path) -> None:
    by_name = ec.simulate("paper-fig4", duration=10.0, localization="ideal", seed=1)
    path = tmp_path / "fig4.yaml"
    path.write_text(builtin_text("paper-fig4"))
    by_path = ec.simulate(path, duration=10.0, localization="ideal", seed=1)
    by_object = ec.simulate(fig4, duration=10.0, localization="ideal", seed=1)
    for run in (by_name, by_path):
        assert run.scenario == by_object.scenario
        np.testing.assert_array_equal(run.arrays["pose"], by_object.arrays["pose"])


@pytest.mark.parametrize("kwargs, lines", [
    ({"seed": "a"}, ["seed must be a non-negative integer, not 'a'"]),
    ({"seed": 1.5}, ["seed must be a non-negative integer, not 1.5"]),
    ({"seed": True}, ["seed must be a non-negative integer, not True"]),
    ({"seed": -1}, ["seed must be a non-negative integer, not -1"]),
    ({"duration": "10"}, ["duration must be a positive finite number of seconds, not '10'"]),
    ({"duration": float("inf")},
     ["duration must be a positive finite number of seconds, not inf"]),
    ({"localization": 3}, ["unknown localization 3 (choose from ideal, laser)"]),
    ({"localization": ["ideal"], "seed": "x", "duration": 0},
     ["unknown localization ['ideal'] (choose from ideal, laser)",
      "seed must be a non-negative integer, not 'x'",
      "duration must be a positive finite number of seconds, not 0"]),
])
def test_simulate_arguments_of_a_wrong_type_are_config_errors(fig4: ec.Scenario,
                                                              kwargs: dict,
                                                              lines: list[str]) -> None:
    with pytest.raises(ec.ConfigError) as info:
        ec.simulate(fig4, **kwargs)
    assert str(info.value).splitlines() == lines


def test_simulate_accepts_numpy_integers_and_floats(fig4: ec.Scenario) -> None:
    run = ec.simulate(fig4, seed=np.int64(4), duration=np.float64(5.0), localization="ideal")
    assert run.seed == 4 and run.scenario.seed == 4 and run.scenario.duration == 5.0
    assert type(run.seed) is int


def test_simulate_refuses_what_is_not_a_scenario() -> None:
    with pytest.raises(ec.ConfigError, match="not int"):
        ec.simulate(3)
    with pytest.raises(ec.ConfigError, match=r"did you mean paper-fig4\?"):
        ec.simulate("paper_fig4")


def test_simulation_error_is_exported_and_raised_when_a_robot_reaches_the_target() -> None:
    assert issubclass(ec.SimulationError, RuntimeError)
    assert not issubclass(ec.SimulationError, ec.ConfigError)
    sc = ec.load_scenario("paper-fig3").replace(planner={"R": 1e-10, "K_rho": 10.0},
                                                duration=5.0)
    with pytest.raises(ec.SimulationError, match="reached the target"):
        ec.simulate(sc, localization="ideal")


def test_with_gains_sets_planner_parameters_too(fig4: ec.Scenario) -> None:
    sc = fig4.with_gains(R=0.7, K_phi=0.2, Kp=1.5)
    assert (sc.planner.R, sc.planner.K_phi, sc.tracker.Kp) == (0.7, 0.2, 1.5)
    assert sc.planner.Omega == fig4.planner.Omega and sc.tracker.Kd == fig4.tracker.Kd
    assert set(ec.PARAMETER_NAMES) == set(ec.GAIN_NAMES) | {"R"}


def test_with_gains_reports_every_bad_name_and_value(fig4: ec.Scenario) -> None:
    with pytest.raises(ec.ConfigError) as info:
        fig4.with_gains(R=-1.0, K_roh=0.2, Kp=0.0)
    lines = str(info.value).splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("unknown gain 'K_roh' (did you mean K_rho?)")
    assert lines[1] == "paper-fig4: planner.R: Input should be greater than 0 (got -1.0)"
    assert lines[2] == "paper-fig4: tracker.Kp: Input should be greater than 0 (got 0.0)"


def test_replace_merges_a_partial_section(fig4: ec.Scenario) -> None:
    sc = fig4.replace(planner={"R": 0.7}, radio={"loss": 0.1})
    assert sc.planner.R == 0.7
    assert sc.planner.model_dump(exclude={"R"}) == fig4.planner.model_dump(exclude={"R"})
    assert sc.radio.loss == 0.1 and sc.radio.range == fig4.radio.range
    v2 = fig4.replace(planner={"version": 2, "s": 20.0, "Omega": None})  # None removes
    assert (v2.planner.version, v2.planner.s, v2.planner.Omega) == (2, 20.0, None)
    assert fig4.replace(tracker={"Kp": None}).tracker.Kp == 1.0  # None: the default
    three = fig4.replace(robots=fig4.model_dump()["robots"][:3], events=[])
    assert [r.id for r in three.robots] == [1, 2, 3] and three.events == []  # lists replace
    with pytest.raises(ec.ConfigError, match=r"planner.Omega does not apply to Version 2"):
        fig4.replace(planner={"version": 2, "s": 20.0})
    with pytest.raises(ec.ConfigError, match=r"unknown key 'planner.K_roh' \(did you mean"):
        fig4.replace(planner={"K_roh": 0.2})
    with pytest.raises(ec.ConfigError, match="missing key 'planner.R'"):
        fig4.replace(planner={"R": None})


def test_planner_and_tracker_gains_are_data(fig4: ec.Scenario) -> None:
    g, t, r = fig4.planner.gains, fig4.tracker.gains, fig4.robot.params
    assert (g.R, g.K_phi, g.Omega) == (0.5, 0.1, 0.06)
    assert (t.Kp, t.Kd) == (1.0, 2.0) and r.body_diameter == 0.13


def test_run_and_scenario_print_short(fig4: ec.Scenario) -> None:
    text = repr(fig4)
    assert text == str(fig4) and "\n" not in text and len(text) < 160
    assert "'paper-fig4'" in text and "4 robots" in text and "700 s" in text
    run = ec.simulate(fig4, duration=40.0, localization="ideal", seed=2)
    lines = repr(run).splitlines()
    assert len(lines) == 2 and all(len(line) < 300 for line in lines), lines
    assert "'paper-fig4'" in lines[0] and "40 s" in lines[0] and "'ideal'" in lines[0]
    assert "seed 2" in lines[0] and f"pose {run.arrays['pose'].shape}" in lines[1]
    assert "nan" not in repr(run).lower()  # no array values


@pytest.mark.parametrize("name, hint", [("paper_fig4", "did you mean paper-fig4?"),
                                        ("paper-fig", "did you mean paper-fig"),
                                        ("paper-fig4.yaml", "did you mean the built-in "
                                                            "'paper-fig4'?")])
def test_unknown_scenario_names_suggest_the_nearest(name: str, hint: str) -> None:
    with pytest.raises(ec.ConfigError) as info:
        ec.load_scenario(name)
    assert hint in str(info.value) and "\n" not in str(info.value)
