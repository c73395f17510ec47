"""`encircle simulate` and `encircle scenarios`: determinism, overrides, round trips."""

import json

import numpy as np
import yaml

from analysis.cli import main
from encircle_core.sim.runfile import read_run
from encircle_core.sim.scenario import builtin_names, builtin_text, parse_scenario


def test_scenarios_list_and_show(capsys):
    assert main(["scenarios"]) == 0
    listing = capsys.readouterr().out
    for name in ("paper-fig3", "paper-fig4"):
        assert name in listing
    assert main(["scenarios", "show", "paper-fig4"]) == 0
    text = capsys.readouterr().out
    assert parse_scenario(text).name == "paper-fig4"


def test_show_output_is_accepted_unchanged(tmp_path, capsys):
    for name in builtin_names():
        assert main(["scenarios", "show", name]) == 0
        path = tmp_path / f"{name}.yaml"
        path.write_text(capsys.readouterr().out)
        assert main(["simulate", str(path), "--localization", "ideal", "--duration", "2", "--out",
                     str(tmp_path / name)]) == 0
        capsys.readouterr()
        assert (tmp_path / name / "run.npz").exists()


def test_same_seed_same_numbers_and_overrides(tmp_path):
    for k in ("a", "b"):
        assert main(["simulate", "paper-fig4", "--localization", "ideal", "--duration", "20",
                     "--seed", "7", "--out",
                     str(tmp_path / k)]) == 0
    a, ia = read_run(tmp_path / "a")
    b, _ = read_run(tmp_path / "b")
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key
    assert ia["seed"] == 7
    assert a["t"][-1] == 20.0


def test_user_yaml_with_moving_target(tmp_path):
    data = yaml.safe_load(builtin_text("paper-fig4"))
    data["events"] = []
    data["robots"] = [r for r in data["robots"] if r["active"]]
    data["target"] = {"waypoints": [[0, 0, 0], [200, 0.6, 0]]}  # 3 mm/s
    data["duration"] = 200.0
    path = tmp_path / "moving.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["simulate", str(path), "--localization", "ideal", "--out",
                 str(tmp_path / "m")]) == 0
    arrays, info = read_run(tmp_path / "m")
    assert np.allclose(arrays["target"][-1], [0.6, 0.0])
    w = info["metrics"]["windows"][-1]
    # a target moving at a tenth of the robots' speed is still encircled
    assert w["target_distance_max_rel_err"] < 0.1
    assert json.loads((tmp_path / "m" / "run.json").read_text())["scenario"]["target"][
        "waypoints"][1] == [200, 0.6, 0]
