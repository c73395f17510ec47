"""`encircle campaign`'s command line: several faults in one call, names it suggests, a
user's scenario kept with its events, a help line for every option, one seed re-run
(ideal localization, short runs)."""

from __future__ import annotations

import copy
import csv

import numpy as np
import pytest
import yaml

from analysis.campaign import campaign_base, plan
from analysis.campaign.faults import get_fault, jitter_start
from analysis.cli import build_parser, main
from encircle_core.sim.scenario import load_scenario

FAST = ["--localization", "ideal", "--duration", "60", "--workers", "1"]


def rows(path):
    return list(csv.DictReader(path.read_text().splitlines()))


def test_repeated_fault_runs_each_fault_in_its_own_folder(tmp_path, capsys):
    both, alone = tmp_path / "both", tmp_path / "alone"
    assert main(["campaign", "--fault", "kidnap", "--fault", "short-radio", "--seeds", "2",
                 *FAST, "--out", str(both)]) == 0
    printed = capsys.readouterr().out
    assert "kidnap (level 1 count)" in printed and "short-radio (level 1.6 ratio)" in printed
    for name in ("kidnap", "short-radio"):
        assert {r["fault"] for r in rows(both / name / "results.csv")} == {name}
    assert not (both / "results.csv").exists()
    assert main(["campaign", "--fault", "kidnap", "--seeds", "2", *FAST,
                 "--out", str(alone)]) == 0
    # a fault's campaign is the same whether it ran alone or beside another
    assert (alone / "results.csv").read_bytes() == (both / "kidnap" / "results.csv").read_bytes()


@pytest.mark.parametrize("args,needle", [
    (["--fault", "kidnap", "--fault", "kidnap"], "--fault kidnap is given twice"),
    (["--fault", "kidnap", "--fault", "join", "--levels", "1,2"], "--levels applies to one"),
    (["--fault", "radioloss"], "unknown fault 'radioloss' (did you mean radio-loss?)"),
    (["--fault", "kidnap", "--fault", "gain-mismatsh"], "(did you mean gain-mismatch?)"),
    (["--fault", "meteor"], "(choose from kidnap, join, "),
    (["--fault", "kidnap", "--first-seed", "-1"], "--first-seed must be 0 or more"),
])
def test_bad_fault_flags_are_one_line(args, needle, tmp_path, capsys):
    out = tmp_path / "x"
    code = main(["campaign", *args, "--seeds", "1", *FAST, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_every_option_has_a_help_line():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["campaign"]
    options = [a for a in sub._actions if a.option_strings and a.dest != "help"]
    assert {"--out", "--resume", "--first-seed", "--fault"} <= {
        s for a in options for s in a.option_strings}
    missing = [a.option_strings[0] for a in options if not (a.help or "").strip()]
    assert missing == []


def test_list_faults_says_what_each_run_gets(capsys):
    assert main(["campaign", "--list-faults"]) == 0
    text = capsys.readouterr().out
    assert "needs" not in text
    assert "radio-loss: every radio message is lost" in text
    assert "; sets radio.loss in each run" in text
    assert "; sets robots[].planner in each run" in text


def five_robots(tmp_path):
    """paper-fig4 with four robots from the start and a fifth joining at 10 s."""
    data = load_scenario("paper-fig4").model_dump(mode="json", exclude_none=True)
    data["robots"][3]["active"] = True
    data["robots"].append({"id": 5, "pose": [-1.3, 0.9, 0.0], "active": False})
    data.update(name="five", duration=80.0,
                events=[{"time": 10.0, "kind": "join", "robot": 5}])
    path = tmp_path / "five.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_scenario_file_keeps_its_events_and_the_fault_adds_its_own(tmp_path, capsys):
    path = five_robots(tmp_path)
    out = tmp_path / "camp"
    assert main(["campaign", "--fault", "kidnap", "--scenario", str(path), "--seeds", "2",
                 "--localization", "ideal", "--workers", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "scenario five: run with its 1 event(s), 80 s" in printed
    got = rows(out / "results.csv")
    # four from the start, the fifth joins, the fault removes one of the first four
    assert [r["n_after"] for r in got] == ["4", "4"]
    assert all(r["robot"] in {"1", "2", "3", "4"} for r in got)
    assert all(24.0 <= float(r["fault_time [s]"]) <= 36.0 for r in got)


def test_first_seed_reruns_one_seed_of_a_campaign(tmp_path):
    whole, one = tmp_path / "whole", tmp_path / "one"
    assert main(["campaign", "--fault", "join", "--seeds", "3", *FAST,
                 "--out", str(whole)]) == 0
    assert main(["campaign", "--fault", "join", "--seeds", "1", "--first-seed", "2", *FAST,
                 "--out", str(one)]) == 0
    assert rows(one / "results.csv") == rows(whole / "results.csv")[2:]


def test_kidnap_draws_only_robots_no_scenario_event_moves(tmp_path):
    """paper-fig4 with its events kept: robots 2 and 3 are kidnapped by the scenario,
    robot 4 joins by it, so the fault can only take robot 1."""
    base = campaign_base(load_scenario("paper-fig4"), keep_events=True)
    tasks = plan(base, "kidnap", range(6), localization="ideal")
    for t in tasks:
        rng = np.random.default_rng(t.seed)
        inj = get_fault("kidnap").apply(jitter_start(copy.deepcopy(base), rng), rng, 1.0)
        assert inj.robot == 1
        assert [e["time"] for e in inj.data["events"]] == sorted(
            e["time"] for e in inj.data["events"])
        assert len(inj.data["events"]) == 4  # the scenario's three and the fault's
