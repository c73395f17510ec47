"""The ``sim`` benchmark group: `encircle bench --only sim --quick` writes the
records (wall times, ratio = baseline / value) and says when a baseline was scaled."""

import json

import numpy as np
import pytest

from analysis.bench.sim import grid_team
from analysis.cli import main


@pytest.mark.slow
def test_sim_bench_writes_time_records(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--only", "sim", "--quick", "--json", str(out)]) == 0
    recs = {r["name"]: r for r in json.loads(out.read_text())["benchmarks"]}
    assert set(recs) == {"sim_fig4_ideal_700s", "sim_n1000_ideal_20s", "tune_update_n10_200s"}
    for r in recs.values():
        assert {"name", "value", "unit", "baseline", "ratio"} <= set(r) <= \
            {"name", "value", "unit", "baseline", "ratio", "note"}
        assert r["unit"] == "s" and r["value"] > 0 and r["baseline"] > 0
        assert np.isclose(r["ratio"], r["baseline"] / r["value"])
        assert "scaled" in r["note"]  # quick mode times a part of the numpy run
    assert "sim_n1000_ideal_20s" in capsys.readouterr().out


def test_grid_team_all_hear_each_other():
    sc = grid_team(1000, 3.0, 20.0, "n1000")
    xy = np.array([r.pose[:2] for r in sc.robots])
    assert len(sc.robots) == 1000 and not sc.events
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    assert d.max() <= sc.radio.range and np.hypot(*xy.T).min() >= 1.0
