"""`encircle campaign`: seeded fault runs, results.csv, recovery times."""

import csv
import math

import numpy as np
import pytest

from analysis.campaign import FAULTS, one_run, strip_events
from analysis.cli import main
from encircle_core.sim.scenario import load_scenario


@pytest.fixture(scope="module")
def base():
    data = strip_events(load_scenario("paper-fig4").model_dump(mode="json"))
    data["duration"] = 240.0
    return data


def test_kidnap_recovers_and_is_deterministic(base):
    a = one_run(base, "kidnap", 3, 0.02)
    b = one_run(base, "kidnap", 3, 0.02)
    assert repr(a) == repr(b)  # same numbers, NaN included
    assert a["n_after"] == 2 and a["success"]
    assert 0 < a["recovery_time"] < base["duration"] - a["fault_time"]
    assert a["final_gap_err"] < 0.02 and a["final_rho_err"] < 0.02


def test_short_radio_fails_exactly_below_the_splay_chord(base):
    chord = 2 * base["planner"]["R"] * np.sin(np.pi / 3)
    rows = [one_run(base, "short-radio", s, 0.02) for s in range(6)]
    assert {r["param"] > chord for r in rows} == {True, False}  # both sides drawn
    for r in rows:
        # without a link between consecutive robots at the splay state, no regular ring
        assert r["success"] == (r["param"] >= chord), r


def test_command_writes_results_csv(tmp_path, capsys):
    out = tmp_path / "camp"
    assert main(["campaign", "--fault", "join", "--seeds", "2", "--duration", "200",
                 "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [int(r["seed"]) for r in rows] == [0, 1]
    assert all(r["fault"] == "join" and r["n_after"] == "4" for r in rows)
    assert all(r["success"] == "True" and math.isfinite(float(r["recovery_time"]))
               for r in rows)
    assert "2/2 recovered" in capsys.readouterr().out


@pytest.mark.parametrize("args,needle", [
    (["--fault", "meteor", "--seeds", "2"], "unknown fault"),
    (["--fault", "join", "--seeds", "0"], "--seeds"),
    (["--fault", "join", "--seeds", "2", "--executor", "dask"], "dask"),
    (["--fault", "join", "--seeds", "2", "--executor", "threads"], "unknown executor"),
])
def test_bad_input(args, needle, tmp_path, capsys):
    assert main(["campaign", *args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_every_fault_is_documented():
    assert set(FAULTS) == {"kidnap", "join", "short-radio"}
    assert all(f.description for f in FAULTS.values())
