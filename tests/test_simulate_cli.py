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


def _fig4_with(tmp_path, **changes):
    data = yaml.safe_load(builtin_text("paper-fig4"))
    data.update(changes)
    path = tmp_path / "fig4-changed.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_check_exits_1_when_a_window_fails_and_each_window_gets_a_line(tmp_path, capsys):
    path = _fig4_with(tmp_path, dt=0.5)  # robot 2 runs away in its start transient
    args = ["simulate", path, "--localization", "ideal", "--out", str(tmp_path / "r")]
    assert main(args) == 0  # judged, not checked
    out = capsys.readouterr()
    lines = [s.strip() for s in out.out.splitlines() if s.strip().startswith(("PASS", "FAIL"))]
    assert [s.split()[0] for s in lines] == ["FAIL", "FAIL", "PASS", "PASS", "FAIL"]
    assert "robot 2's distance to the target" in out.err
    assert main([*args, "--check"]) == 1
    info = json.loads((tmp_path / "r" / "run.json").read_text())
    assert info["verdict"]["pass"] is False
    assert [w["pass"] for w in info["verdict"]["windows"]] == [False, False, True, True]


def test_check_exits_0_on_paper_fig4_in_the_ideal_loop(tmp_path, capsys):
    assert main(["simulate", "paper-fig4", "--localization", "ideal", "--check", "--out",
                 str(tmp_path)]) == 0
    assert capsys.readouterr().out.splitlines()[-1].startswith("PASS")


def test_a_tolerance_option_replaces_the_default(tmp_path, capsys):
    assert main(["simulate", "paper-fig4", "--localization", "ideal", "--duration", "200",
                 "--tolerance", "angular_speed=0.3", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    tol = json.loads((tmp_path / "run.json").read_text())["verdict"]["tolerances"]
    assert tol == {"target_distance": 0.02, "consecutive_distance": 0.02, "angular_speed": 0.3}


def test_bad_options_are_refused_one_line_each(tmp_path, capsys):
    assert main(["simulate", "paper-fig4", "--duration", "-1", "--tolerance", "gap=2",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "--duration" in err[0] and "unknown quantity 'gap'" in err[1]
    assert not (tmp_path / "run.json").exists()


def test_a_dt_outside_the_sampled_data_bound_is_refused_unless_allowed(tmp_path, capsys):
    path = _fig4_with(tmp_path, dt=5.0)
    out = tmp_path / "r"
    assert main(["simulate", path, "--localization", "ideal", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sampled-data stability bound" in err[0]
    assert "--allow-unstable-dt" in err[0] and not out.exists()
    assert main(["simulate", path, "--localization", "ideal", "--out", str(out),
                 "--allow-unstable-dt", "--check"]) == 1
    err = capsys.readouterr().err
    assert "warning: dt = 5 s is outside the sampled-data stability bound" in err


def test_every_builtin_scenario_passes_check_in_the_ideal_loop(tmp_path, capsys):
    for name in builtin_names():
        assert main(["simulate", name, "--localization", "ideal", "--check", "--out",
                     str(tmp_path / name)]) == 0, name
        assert capsys.readouterr().out.splitlines()[-1].startswith("PASS"), name


def test_the_scenario_localization_mode_runs_unless_the_flag_overrides_it(tmp_path):
    text = builtin_text("paper-fig4").replace("duration: 700.0", "duration: 2.0")
    data = yaml.safe_load(text)
    data["events"] = [e for e in data["events"] if e["time"] <= 2.0]
    data["robots"] = [r for r in data["robots"] if r.get("active", True)]
    data.setdefault("localization", {})["mode"] = "ideal"
    path = tmp_path / "ideal.yaml"
    path.write_text(yaml.safe_dump(data))
    for flags, mode in (([], "ideal"), (["--localization", "laser"], "laser")):
        out = tmp_path / mode
        assert main(["simulate", str(path), "--out", str(out), *flags]) == 0
        assert json.loads((out / "run.json").read_text())["localization"] == mode
