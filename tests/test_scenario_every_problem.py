"""Every problem of a scenario at once: field errors and cross-field checks (events, robots,
versions, placement) in one pass, one line each, robots named by id; an event after a
file's own duration is one of them, while a run shortened in code may end before it."""

from __future__ import annotations

import copy
import itertools

import numpy as np
import pytest
import yaml

import encircle_core as ec
from analysis.cli import main
from encircle_core.sim.scenario import builtin_text, parse_scenario, scenario_from_dict

BASE = yaml.safe_load(builtin_text("paper-fig4"))


def _set(data: dict, path: tuple, value: object) -> None:
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


# (path, bad value, the line it gives): each alone is exactly one problem, and none hides
# another (paper-fig4: robots 1-3 active, 4 joins at 200 s, 2 and 3 are kidnapped later)
FAULTS = {
    "negative gain": (("planner", "K_phi"), -0.1,
                      "planner.K_phi: Input should be greater than 0 (got -0.1)"),
    "zero Omega": (("planner", "Omega"), 0,
                   "planner.Omega must be nonzero (a standing reference makes the DFL "
                   "tracker singular)"),
    "unknown robot": (("events", 1, "robot"), 9, "events[1].robot: robot 9 is not in robots"),
    "late event": (("events", 2, "time"), 900.0,
                   "events[2].time: t=900 s is after the scenario's duration (700 s); the "
                   "run would end before it"),
    "on the target": (("robots", 2, "pose"), [0.05, 0.0, 1.0],
                      "robot 3 is on the target (0.05 m from it; at least the body "
                      "diameter 0.13 m is needed)"),
    "NaN gain": (("tracker", "Kd"), float("nan"),
                 "tracker.Kd: Input should be a finite number (got nan)"),
    "pose on a kidnap": (("events", 1, "pose"), [1.0, 1.0, 0.0],
                         "events[1]: only a join event takes a pose"),
    "bad pose": (("robots", 0, "pose"), [1.0, 2.0],
                 "robots[id=1].pose: List should have at least 3 items after validation, "
                 "not 2 (got [1.0, 2.0])"),
    "own Omega zero": (("robots", 1, "planner"), {"Omega": 0.0},
                       "robots[id=2].planner.Omega must be nonzero"),
}


def file_problems(data: dict) -> list[str]:
    """The lines of the ConfigError for ``data`` read as a scenario file named 'f'."""
    with pytest.raises(ec.ConfigError) as info:
        parse_scenario(yaml.safe_dump(data), origin="f")
    lines = str(info.value).splitlines()
    assert all(line.startswith("f: ") for line in lines), lines
    return [line.removeprefix("f: ") for line in lines]


@pytest.mark.parametrize("name", sorted(FAULTS))
def test_each_fault_alone_is_one_line(name: str) -> None:
    data = copy.deepcopy(BASE)
    path, value, line = FAULTS[name]
    _set(data, path, value)
    assert file_problems(data) == [line]


@pytest.mark.parametrize("names", list(itertools.combinations(sorted(FAULTS), 3)))
def test_three_faults_give_their_three_lines_at_once(names: tuple[str, ...]) -> None:
    data = copy.deepcopy(BASE)
    for name in names:
        path, value, _ = FAULTS[name]
        _set(data, path, value)
    assert sorted(file_problems(data)) == sorted(FAULTS[n][2] for n in names)


def test_all_faults_at_once() -> None:
    data = copy.deepcopy(BASE)
    for path, value, _ in FAULTS.values():
        _set(data, path, value)
    assert sorted(file_problems(data)) == sorted(line for _, _, line in FAULTS.values())


def test_the_issue_example_reports_all_three_in_the_cli(tmp_path, capsys) -> None:
    data = copy.deepcopy(BASE)
    data["planner"]["K_phi"] = -0.1
    data["planner"]["Omega"] = 0
    data["events"][0]["robot"] = 7
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    head = f"encircle simulate: error: {path}: "
    assert [line.removeprefix(head) for line in err] == [
        "planner.K_phi: Input should be greater than 0 (got -0.1)",
        "planner.Omega must be nonzero (a standing reference makes the DFL tracker "
        "singular)",
        "events[0].robot: robot 7 is not in robots",
        "robot 4 is inactive and never joins"], err
    assert not out.exists()


def test_a_misspelt_section_hides_its_consequences() -> None:
    """``evnts`` for ``events``: one line, not also 'robot 4 is inactive and never joins'
    (the check would read the defaults the typo left behind)."""
    data = copy.deepcopy(BASE)
    data["evnts"] = data.pop("events")
    assert file_problems(data) == ["unknown key 'evnts' (did you mean events?)"]
    data = copy.deepcopy(BASE)
    data["robot"]["body_diametre"] = data["robot"].pop("body_diameter")
    data["robots"][1]["pose"] = [1.25, 0.4, 0.0]  # 5 cm from robot 1: would overlap
    assert file_problems(data) == ["unknown key 'robot.body_diametre' (did you mean "
                                   "body_diameter?)"]


def test_cross_field_problems_are_collected_too() -> None:
    data = copy.deepcopy(BASE)
    data["robots"][1]["pose"] = [1.21, 0.41, 0.0]       # on robot 1
    data["events"].append({"time": 250.0, "kind": "join", "robot": 4})   # joins twice
    data["events"].append({"time": 650.0, "kind": "kidnap", "robot": 3})  # gone already
    assert file_problems(data) == [
        "robot 4 joins at t=250.0 but is already taking part",
        "robot 3 is kidnapped at t=650.0 but is not taking part then",
        "robots 1 and 2 are on each other (0.0141 m apart; body diameter 0.13 m)"]


def test_robots_are_named_by_id_or_by_index_when_the_id_is_unusable() -> None:
    data = copy.deepcopy(BASE)
    data["robots"][3]["pose"] = "far"
    assert file_problems(data) == ["robots[id=4].pose: Input should be a valid list "
                                   "(got 'far')"]
    data["robots"][3]["id"] = 1  # a duplicate id: the path falls back to the list index
    lines = file_problems(data)
    assert "robots[3].pose: Input should be a valid list (got 'far')" in lines
    assert "robot id 1 is used twice" in lines


def test_an_event_after_the_file_duration_is_an_error_but_code_may_shorten() -> None:
    data = copy.deepcopy(BASE)
    data["duration"] = 500.0  # the kidnap at 600 s would never happen
    assert file_problems(data) == [
        "events[2].time: t=600 s is after the scenario's duration (500 s); the run would "
        "end before it"]
    assert scenario_from_dict(copy.deepcopy(data)).duration == 500.0  # built in code
    with pytest.raises(ec.ConfigError, match="after the scenario's duration"):
        scenario_from_dict(data, events_within_duration=True)
    data["events"][2]["time"] = 500.0  # at the last step: it happens
    assert parse_scenario(yaml.safe_dump(data)).events[2].time == 500.0


def test_a_run_shortened_by_the_user_ends_before_later_events(tmp_path, capsys) -> None:
    sc = ec.load_scenario("paper-fig4")
    run = ec.simulate(sc, duration=250.0, localization="ideal")
    assert [e["kind"] for e in run.events] == ["join"]  # the kidnaps lie after 250 s
    assert run.scenario.duration == 250.0 and len(run.scenario.events) == 3
    run.save(tmp_path / "r")
    assert ec.load_run(tmp_path / "r").scenario == run.scenario
    code = main(["simulate", "paper-fig4", "--localization", "ideal", "--duration", "30",
                 "--out", str(tmp_path / "cli")])
    assert code == 0, capsys.readouterr().err
    info = ec.load_run(tmp_path / "cli")
    assert info.events == [] and np.isclose(info.arrays["t"][-1], 30.0)


def test_a_file_invalid_by_itself_stays_invalid_under_a_longer_duration(tmp_path,
                                                                          capsys) -> None:
    data = copy.deepcopy(BASE)
    data["duration"] = 100.0
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    code = main(["simulate", str(path), "--duration", "700", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 3 and all("after the scenario's duration" in e
                                               for e in err), err
