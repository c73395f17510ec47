"""Bad input: one line naming the problem, exit status 2, never a traceback."""

import copy
import subprocess
import sys

import pytest
import yaml

from analysis.cli import main
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import (
    builtin_names,
    builtin_text,
    load_scenario,
    scenario_from_dict,
)

BASE = yaml.safe_load(builtin_text("paper-fig4"))


def variant(**changes):
    data = yaml.safe_load(builtin_text("paper-fig4"))
    for path, value in changes.items():
        node = data
        keys = path.split("__")
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        last = keys[-1]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return data


def run_cli(args, capsys):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.err


CASES = {
    "unknown key": (variant(planner__K_ph=0.1), "unknown key 'planner.K_ph'"),
    "wrong type": (variant(planner__R="half a metre"), "planner.R"),
    "NaN": (variant(planner__K_phi=float("nan")), "planner.K_phi"),
    "non-positive gain": (variant(planner__K_rho=-0.1), "planner.K_rho"),
    "zero radius": (variant(planner__R=0.0), "planner.R"),
    "robot on the target": (variant(robots__0__pose=[0.01, 0.0, 0.0]), "on the target"),
    "robots on each other": (variant(robots__1__pose=[1.2, 0.41, 0.0]), "on each other"),
    "event for an unknown robot": (variant(events__1__robot=9), "robot 9"),
    "missing key": ({k: v for k, v in BASE.items() if k != "planner"}, "missing key"),
    "NaN in a pose": (variant(robots__0__pose=[float("nan"), 0.0, 0.0]),
                      "robots[id=1].pose"),
    "event after the duration": (variant(events__2__time=900.0), "after the scenario's"),
    "bool for a number": (variant(duration=True), "duration"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_scenario(name, tmp_path, capsys):
    data, needle = CASES[name]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    code, err = run_cli(["simulate", str(path), "--out", str(out)], capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert needle in err
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("text,needle", [
    ("planner: [1, 2\n", "malformed YAML"),
    ("- just a list\n", "YAML mapping"),
    (":\n  - : :\n\t bad", "malformed YAML"),
])
def test_malformed_yaml(text, needle, tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    code, err = run_cli(["simulate", str(path)], capsys)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args,needle", [
    (["simulate", "no-such-scenario"], "unknown scenario 'no-such-scenario'"),
    (["simulate", "missing.yaml"], "does not exist"),
    (["simulate", "paper-fig4", "--duration", "-5"], "--duration"),
    (["simulate", "paper-fig4", "--duration", "nan"], "--duration"),
    (["simulate", "paper-fig4", "--seed", "-1"], "--seed"),
    (["simulate", "paper-fig4", "--localization", "sonar"], "invalid choice"),
    (["scenarios", "show", "nope"], "unknown scenario"),
    (["bench", "--only", "nope"], "unknown benchmark"),
])
def test_bad_command_line(args, needle, capsys):
    try:
        code, err = run_cli(args, capsys)
    except SystemExit as exc:  # argparse's own errors
        code, err = exc.code, capsys.readouterr().err
    assert code == 2, err
    assert needle in err and len(err.strip().splitlines()) == 1, err


def test_existing_output_is_kept_on_error(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "run.json").write_text("previous")
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(variant(planner__K_phi=0)))
    assert run_cli(["simulate", str(bad), "--out", str(out)], capsys)[0] == 2
    assert (out / "run.json").read_text() == "previous"


@pytest.mark.slow
def test_real_process_prints_no_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("planner: {R: -1}\n")
    proc = subprocess.run([sys.executable, "-m", "analysis.cli", "simulate", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    # R <= 0, K_rho and K_phi missing, then the scenario's own missing keys, then the
    # cross-field check that still applies (Version 1 by default, no Omega)
    assert lines == [f"encircle simulate: error: {bad}: {p}" for p in (
        "planner.R: Input should be greater than 0 (got -1)",
        "missing key 'duration'", "missing key 'name'", "missing key 'planner.K_phi'",
        "missing key 'planner.K_rho'", "missing key 'robots'",
        "Version 1 needs planner.Omega")], lines


def problems(data):
    """The lines of the ConfigError for ``data`` (each prefixed by the origin 'x')."""
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(data, origin="x")
    lines = str(info.value).splitlines()
    assert all(line.startswith("x: ") for line in lines), lines
    return [line.removeprefix("x: ") for line in lines]


def renamed(data, path, new):
    """``data`` with the key at dotted ``path`` renamed to ``new`` (same value)."""
    *head, last = path.split(".")
    node = data
    for k in head:
        node = node[k]
    node[new] = node.pop(last)
    return data


def test_typo_names_the_unknown_key_and_the_one_meant():
    lines = problems(renamed(copy.deepcopy(BASE), "planner.K_rho", "K_roh"))
    assert lines == ["unknown key 'planner.K_roh' (did you mean K_rho?)"]


def test_typo_of_a_key_with_a_default_is_suggested_too():
    data = copy.deepcopy(BASE)
    data["radio"]["rnage"] = 2.0
    data["robots"][0]["activ"] = True
    assert problems(data) == ["unknown key 'radio.rnage' (did you mean range?)",
                              "unknown key 'robots[id=1].activ' (did you mean active?)"]


def test_unknown_key_far_from_any_gets_no_suggestion():
    data = copy.deepcopy(BASE)
    data["planner"]["zzz"] = 1
    assert problems(data) == ["unknown key 'planner.zzz'"]


def test_every_problem_is_reported_one_line_each():
    data = renamed(copy.deepcopy(BASE), "planner.K_phi", "K_hpi")
    data["duration"] = -1
    data["robots"][1]["pose"] = "here"
    data["tracker"]["Kp"] = float("nan")
    lines = problems(data)
    assert lines == [
        "duration: Input should be greater than 0 (got -1)",
        "unknown key 'planner.K_hpi' (did you mean K_phi?)",
        "tracker.Kp: Input should be a finite number (got nan)",
        "robots[id=2].pose: Input should be a valid list (got 'here')"], lines


def test_renamed_robots_does_not_dump_the_robot_list():
    lines = problems(renamed(copy.deepcopy(BASE), "robots", "robot"))
    assert len(lines) == 2 and all(len(line) < 120 for line in lines), lines
    assert "pose" not in " ".join(lines)  # no robot printed
    assert "got a list of 4 items" in lines[0]
    assert lines[1] == "missing key 'robots' (is 'robot' meant to be 'robots'?)"


def test_long_values_are_shortened():
    data = copy.deepcopy(BASE)
    data["name"] = ["x" * 10] * 50
    data["planner"]["R"] = "y" * 500
    lines = problems(data)
    assert "got a list of 50 items" in lines[0]
    assert "(502 characters)" in lines[1] and len(lines[1]) < 140


def test_waypoint_error_does_not_repeat_its_prefix():
    data = copy.deepcopy(BASE)
    data["target"] = {"waypoints": [[10.0, 0.0, 0.0], [5.0, 1.0, 0.0]]}
    assert problems(data) == ["target.waypoints times must be strictly increasing"]


@pytest.mark.parametrize("version,extra,need", [
    (1, {"s": 2.0}, {}), (1, {"K_Omega": 0.5}, {}), (1, {"xi": {1: 0.1}}, {}),
    (2, {"Omega": 0.06}, {"s": 20.0}), (2, {"K_Omega": 0.5}, {"s": 20.0}),
    (2, {"xi": {1: 0.1}}, {"s": 20.0}),
    (3, {"Omega": 0.06}, {"K_Omega": 0.5, "xi": {1: 0.1}}),
    (3, {"s": 2.0}, {"K_Omega": 0.5, "xi": {1: 0.1}}),
])
def test_keys_of_another_planner_version_are_rejected(version, extra, need):
    data = copy.deepcopy(BASE)
    planner = {k: v for k, v in data["planner"].items() if k != "Omega"}
    data["planner"] = {**planner, "version": version, **need}
    if version == 1:
        data["planner"]["Omega"] = 0.06
    scenario_from_dict(copy.deepcopy(data))  # valid without the extra key
    data["planner"].update(extra)
    (key,) = extra
    key = "forcing" if key == "xi" else key  # xi is read as forcing, its older key
    assert problems(data) == [f"planner.{key} does not apply to Version {version} (only to "
                              f"Version {1 if key == 'Omega' else 2 if key == 's' else 3}); "
                              f"remove it"]


def test_all_inapplicable_keys_are_listed():
    data = copy.deepcopy(BASE)
    data["planner"].update(version=2, K_Omega=0.5, xi={1: 0.1})
    assert problems(data) == [
        "Version 2 needs planner.s",
        "planner.Omega does not apply to Version 2 (only to Version 1); remove it",
        "planner.K_Omega does not apply to Version 2 (only to Version 3); remove it",
        "planner.forcing does not apply to Version 2 (only to Version 3); remove it"]


def test_dumped_scenarios_still_load():
    """A scenario as run (its ``model_dump``, with None for the other versions' keys, as
    run.json holds it) loads back unchanged."""
    for name in builtin_names():
        sc = load_scenario(name)
        assert scenario_from_dict(sc.model_dump(mode="json")) == sc


def test_cli_prints_each_problem_on_its_own_line(tmp_path, capsys):
    data = renamed(copy.deepcopy(BASE), "planner.K_rho", "K_roh")
    data["planner"]["s"] = 3.0
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    code, err = run_cli(["simulate", str(path), "--out", str(out)], capsys)
    assert code == 2 and not out.exists()
    assert err.splitlines() == [
        f"encircle simulate: error: {path}: unknown key 'planner.K_roh' (did you mean K_rho?)",
        f"encircle simulate: error: {path}: planner.s does not apply to Version 1 "
        "(only to Version 2); remove it"]
