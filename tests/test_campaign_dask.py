"""Determinism: the same scenario and seed give the same run (laser loop), different seeds
different ones, and a campaign gives byte-identical results.csv and summary.json on local
processes, on a Dask LocalCluster, and on an existing Dask scheduler."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from distributed import LocalCluster

from analysis.campaign import campaign_base, plan, run_campaign
from analysis.cli import main
from encircle_core.sim.runfile import read_run, save_run
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate


def same_arrays(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f")
        for k in a)


@pytest.fixture(scope="module")
def laser_runs(tmp_path_factory):
    sc = load_scenario("paper-fig4")
    out = {}
    for name, seed in (("a", 4), ("b", 4), ("c", 5)):
        d = tmp_path_factory.mktemp(name)
        save_run(simulate(sc, localization="laser", seed=seed, duration=12.0), d)
        out[name] = read_run(d)[0]
    return out


def test_same_seed_same_run_npz(laser_runs):
    assert same_arrays(laser_runs["a"], laser_runs["b"])


def test_different_seeds_differ(laser_runs):
    a, c = laser_runs["a"], laser_runs["c"]
    assert not same_arrays(a, c)
    # odometry noise and the laser differ: the estimates, hence the commands, differ
    assert not np.array_equal(a["est_polar"], c["est_polar"], equal_nan=True)
    assert not np.array_equal(a["pose"], c["pose"], equal_nan=True)


def test_same_arrays_can_fail(laser_runs):
    b = dict(laser_runs["b"])
    b["pose"] = b["pose"].copy()
    b["pose"][-1, 0, 0] = np.nextafter(b["pose"][-1, 0, 0], np.inf)
    assert not same_arrays(laser_runs["a"], b)


ARGS = ["campaign", "--fault", "kidnap", "--seeds", "2", "--localization", "ideal",
        "--duration", "100", "--workers", "2"]


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("camp")
    assert main([*ARGS, "--out", str(root / "proc")]) == 0
    assert main([*ARGS, "--executor", "dask", "--out", str(root / "dask")]) == 0
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                      dashboard_address=":0", silence_logs=logging.ERROR) as cluster:
        assert main([*ARGS, "--executor", "dask", "--scheduler", cluster.scheduler_address,
                     "--out", str(root / "sched")]) == 0
    return root


@pytest.mark.parametrize("name", ["results.csv", "summary.json"])
def test_results_are_byte_identical_across_executors(outputs, name):
    proc = (outputs / "proc" / name).read_bytes()
    assert proc == (outputs / "dask" / name).read_bytes()
    assert proc == (outputs / "sched" / name).read_bytes()
    assert b"True" in proc or b"success_rate" in proc


def test_timings_say_where_the_runs_went(outputs):
    import json

    t = {k: json.loads((outputs / k / "timings.json").read_text())
         for k in ("proc", "dask", "sched")}
    assert t["proc"]["executor"] == "processes"
    assert t["dask"]["executor"] == "dask" and t["dask"]["scheduler"] == "LocalCluster"
    assert t["sched"]["scheduler"].startswith("tcp://") and t["sched"]["workers"] == 2


def test_rows_come_back_in_task_order_whatever_finishes_first():
    """Processes here; the Dask runs above give the same bytes, hence the same order."""
    base = campaign_base(load_scenario("paper-fig4"), 30.0)
    tasks = plan(base, "short-radio", [3, 0, 2, 1], levels=[1.2], localization="ideal")
    rows, _ = run_campaign(tasks, executor="processes", workers=2)
    assert [r["seed"] for r in rows] == [3, 0, 2, 1]


@pytest.mark.slow
def test_unreachable_scheduler_is_one_line(tmp_path, capsys):
    code = main([*ARGS, "--executor", "dask", "--scheduler", "tcp://127.0.0.1:9",
                 "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and "cannot reach the Dask scheduler" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "x").exists()
