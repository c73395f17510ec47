"""Bad input: one line naming the problem, exit status 2, never a traceback."""

import subprocess
import sys

import pytest
import yaml

from analysis.cli import main
from encircle_core.sim.scenario import builtin_text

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
    "NaN in a pose": (variant(robots__0__pose=[float("nan"), 0.0, 0.0]), "robots.0.pose"),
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


def test_real_process_prints_no_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("planner: {R: -1}\n")
    proc = subprocess.run([sys.executable, "-m", "analysis.cli", "simulate", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
