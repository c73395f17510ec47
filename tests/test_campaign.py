"""`encircle campaign`: fault registry, success criteria, sweeps, files, bad input (ideal
localization and short runs, to stay fast; the laser-loop figures are in the report)."""

import copy
import csv
import json
import math

import numpy as np
import pytest

from analysis.campaign import (
    FAULTS,
    Task,
    campaign_base,
    check_supported,
    formation_errors,
    judge,
    one_run,
    plan,
)
from analysis.cli import main
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import load_scenario

SUPPORTED = ("kidnap", "join", "kidnap-relocate", "short-radio", "target-speed",
             "radio-loss", "radio-delay", "gain-mismatch")
LASER_ONLY = ("dropout", "odometry-bias", "clutter")


@pytest.fixture(scope="module")
def base():
    return campaign_base(load_scenario("paper-fig4"), 150.0)


def task(base, fault, seed, level=None, **kw):
    f = FAULTS[fault]
    return Task(base, fault, f.default if level is None else level, seed, "ideal",
                kw.pop("tol", f.tol), **kw)


def test_registry_lists_every_supported_fault():
    assert set(FAULTS) == set(SUPPORTED) | set(LASER_ONLY)
    assert all(FAULTS[f].laser_only for f in LASER_ONLY)
    for f in FAULTS.values():
        assert f.description and f.magnitude and f.unit and math.isfinite(f.default)


def test_kidnap_recovers_and_is_deterministic(base):
    a, _ = one_run(task(base, "kidnap", 3))
    b, _ = one_run(task(base, "kidnap", 3))
    assert a == b
    assert a["n_after"] == 2 and a["success"]
    assert 0 < a["recovery_time"] < 150 - a["fault_time"]
    assert max(a["radius_err"], a["spacing_err"], a["phase_err"]) < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("fault", SUPPORTED)
def test_default_magnitude_succeeds(base, fault):
    row, _ = one_run(task(base, fault, 0))
    assert row["success"], row


@pytest.mark.slow
@pytest.mark.parametrize("fault", ("radio-loss", *LASER_ONLY))
def test_default_magnitude_succeeds_in_the_laser_loop(base, fault):
    f = FAULTS[fault]
    row, _ = one_run(Task(base, fault, f.default, 0, "laser", f.tol))
    assert row["success"], row
    assert max(row["radius_err"], row["spacing_err"], row["phase_err"]) < f.tol


def test_radio_loss_beyond_one_fails_in_one_line(base):
    with pytest.raises(ConfigError, match="probability in"):
        one_run(task(base, "radio-loss", 0, 1.0))


def test_short_radio_fails_below_the_splay_chord(base):
    rows = [one_run(task(base, "short-radio", s, level))[0]
            for s in (0, 1) for level in (0.8, 1.2)]
    # without a link between consecutive robots at the splay state, no regular ring
    assert [r["success"] for r in rows] == [False, True, False, True], rows


def test_target_speed_breaks_down_when_fast(base):
    slow, _ = one_run(task(base, "target-speed", 0, 0.05))
    fast, _ = one_run(task(base, "target-speed", 0, 1.5))
    assert slow["success"] and not fast["success"] and fast["recovery_time"] is None


def test_kidnap_relocate_puts_the_same_robot_back(base):
    row, _ = one_run(task(base, "kidnap-relocate", 1))
    assert row["n_after"] == 3 and row["success"]


def test_two_robots_off_by_23_degrees_fail_the_phase_test():
    """n = 2 at exact radius with gap pi - 23 deg: the distance is within 2% of 2R, the
    phase gap is not (the criterion tests phase, not only distance)."""
    R, gap = 0.5, math.pi - math.radians(23)
    t = np.array([0.0, 1.0])
    pose = np.array([[[R, 0.0, 0.0], [R * math.cos(gap), R * math.sin(gap), 0.0]]] * 2)
    arrays = {"t": t, "pose": pose, "active": np.ones((2, 2), bool), "target": np.zeros((2, 2))}
    err = formation_errors(arrays, R)
    assert err["spacing"][0] < 0.021 and err["radius"][0] < 1e-12
    assert err["phase"][0] == pytest.approx(math.radians(23) / math.pi)
    assert not judge(arrays, R, 0.0, 0.02, 0.5).success
    pose[:, 1, :2] = [-R, 0.0]  # antipodal: passes
    assert judge(arrays, R, 0.0, 0.02, 0.5).success


def test_a_fault_needing_an_unknown_key_is_refused_in_one_line(base):
    """check_supported asks the scenario validator: a key it does not know is refused."""
    from dataclasses import replace

    fake = replace(FAULTS["radio-loss"], name="radio-jam", needs=("radio.jam",),
                   apply=lambda data, rng, level: FAULTS["radio-loss"].apply(
                       {**data, "radio": {**data["radio"], "jam": level}}, rng, 0.1))
    with pytest.raises(ConfigError) as info:
        check_supported(fake, base)
    assert str(info.value) == ("fault radio-jam sets scenario key radio.jam in each run, "
                               "which this simulator does not know")
    for fault in FAULTS.values():
        check_supported(fault, base)  # every listed fault is supported


@pytest.mark.slow
def test_gain_mismatch_grows_the_phase_error_with_the_spread(base):
    small = one_run(task(base, "gain-mismatch", 0, 0.05))[0]
    large = one_run(task(base, "gain-mismatch", 0, 0.3))[0]
    assert small["success"] and not large["success"]
    assert large["phase_err"] > 3 * small["phase_err"]


def test_plan_is_one_task_per_level_value_and_seed(base):
    tasks = plan(base, "short-radio", range(3), levels=[0.8, 1.2],
                 sweep=("planner.K_phi", [0.1, 0.2]), localization="ideal")
    assert [(t.level, t.sweep_value, t.seed) for t in tasks] == [
        (lv, v, s) for lv in (0.8, 1.2) for v in (0.1, 0.2) for s in range(3)]


@pytest.mark.parametrize("kw,needle", [
    ({"levels": [5.0]}, "removes 1 to 2 robots"),
    ({"levels": [1.5]}, "removes 1 to 2 robots"),
    ({"sweep": ("planner.K_phi", [-1.0])}, "sweep planner.K_phi=-1: planner.K_phi"),
    ({"sweep": ("planner.K_fi", [1.0])}, "unknown key 'planner.K_fi' (did you mean K_phi?)"),
    ({"localization": "sonar"}, "unknown localization"),
    ({"tol": 2.0}, "tolerance"),
])
def test_plan_refuses_bad_input(base, kw, needle):
    with pytest.raises(ConfigError) as info:
        plan(base, "kidnap", range(2), **{"localization": "ideal", **kw})
    assert needle in str(info.value)


def test_laser_only_fault_refuses_ideal(base):
    with pytest.raises(ConfigError, match="does not apply with ideal localization"):
        plan(base, "dropout", range(2), localization="ideal")


def test_command_writes_results_summary_timings_plot(tmp_path, capsys):
    out = tmp_path / "camp"
    assert main(["campaign", "--fault", "short-radio", "--seeds", "2", "--levels", "0.8,1.2",
                 "--localization", "ideal", "--duration", "100", "--out", str(out)]) == 0
    text = (out / "results.csv").read_text()
    rows = list(csv.DictReader(text.splitlines()))
    assert list(rows[0]) == ["seed", "fault", "level [ratio]", "fault_time [s]", "robot",
                             "n_after", "success", "recovery_time [s]", "radius_err [rel]",
                             "spacing_err [rel]", "phase_err [rel]"]
    assert [(r["level [ratio]"], r["seed"]) for r in rows] == [
        ("0.8", "0"), ("0.8", "1"), ("1.2", "0"), ("1.2", "1")]
    assert "nan" not in text.lower()
    assert all(r["robot"] == "" for r in rows)  # not applicable: empty, not nan
    assert all(r["recovery_time [s]"] == "" for r in rows if r["success"] == "False")
    for r in rows:  # 6 significant digits at most
        for k in ("radius_err [rel]", "spacing_err [rel]", "phase_err [rel]"):
            assert len(r[k].split("e")[0].replace(".", "").lstrip("0")) <= 6, r[k]
    summary = json.loads((out / "summary.json").read_text())
    assert [g["success_rate"] for g in summary["levels"]] == [0.0, 1.0]
    assert summary["levels"][1]["recovery_time_quantiles_s"]["q50"] > 0
    assert summary["levels"][0]["recovery_time_quantiles_s"] is None
    timings = json.loads((out / "timings.json").read_text())
    assert len(timings["run_seconds"]) == 4 and timings["executor"] == "processes"
    assert (out / "campaign.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "short-radio (level 0.8 ratio): 0/2 recovered" in capsys.readouterr().out


def test_sweep_of_a_gain_gets_its_column(tmp_path):
    out = tmp_path / "sweep"
    assert main(["campaign", "--fault", "kidnap", "--seeds", "1", "--sweep", "K_phi=0.1,0.2",
                 "--localization", "ideal", "--duration", "150", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [r["planner.K_phi [1/s]"] for r in rows] == ["0.1", "0.2"]
    assert all(r["success"] == "True" for r in rows)
    # a faster phase gain recovers faster
    assert float(rows[1]["recovery_time [s]"]) < float(rows[0]["recovery_time [s]"])


def test_list_faults_prints_every_fault(capsys):
    assert main(["campaign", "--list-faults"]) == 0
    text = capsys.readouterr().out
    for f in FAULTS.values():
        assert f"{f.name}: " in text and f"[{f.unit}], default {f.default:g}" in text
    assert text.count("success: radius, spacing and phase") == len(FAULTS)


@pytest.mark.parametrize("args,needle", [
    (["--fault", "meteor", "--seeds", "2"], "unknown fault"),
    (["--fault", "join", "--seeds", "0"], "--seeds"),
    (["--fault", "join", "--seeds", "2", "--executor", "threads"], "unknown executor"),
    (["--fault", "join", "--seeds", "2", "--scheduler", "tcp://x:1"], "--executor dask"),
    (["--fault", "join", "--seeds", "2", "--levels", "1,x"], "--levels: 'x' is not a number"),
    (["--fault", "join", "--seeds", "2", "--levels", "0.2"], "beyond R"),
    (["--fault", "join", "--seeds", "2", "--sweep", "K_phi"], "KEY=v1,v2"),
    (["--fault", "join", "--seeds", "2", "--sweep", "K_phi=nan"], "not a finite number"),
    (["--fault", "join", "--seeds", "2", "--duration", "-1"], "--duration"),
    (["--seeds", "2"], "--fault is required"),
])
def test_bad_input(args, needle, tmp_path, capsys):
    code = main(["campaign", *args, "--localization", "ideal", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "x").exists()


def test_campaign_base_drops_events_and_none_keys():
    base = campaign_base(load_scenario("paper-fig4"))
    assert base["events"] == [] and [r["id"] for r in base["robots"]] == [1, 2, 3]
    assert "s" not in base["planner"] and base["duration"] == 200.0
    assert copy.deepcopy(base) == base
