"""The planner benchmark: the compiled fused step, the vectorized step and both per-robot
loops compute the same numbers, and `encircle bench --only planner` writes records in
the format of docs/architecture.md, "Contracts"."""

import json

import numpy as np
import pytest

from analysis.bench import planner
from analysis.cli import main


def test_three_implementations_agree(rng):
    pose, st = planner.make_team(37, rng)
    for _ in range(30):  # a few steps, so that saturation and re-ordering are exercised
        vp, vs = planner.vector_step(pose, st)
        lp, ls = planner.library_loop_step(pose, st)
        sp, ss = planner.loop_step(pose.tolist(), np.stack(st, -1).tolist())
        cp, cs = planner.compiled_step(pose, st)
        assert np.allclose(vp, cp, atol=1e-12, rtol=0)
        assert np.allclose(np.stack(vs), np.stack(cs), atol=1e-12, rtol=0)
        assert np.allclose(vp, lp, atol=1e-12) and np.allclose(vp, sp, atol=1e-12)
        for a, b in zip(vs, ls, strict=True):
            assert np.allclose(a, b, atol=1e-12)
        assert np.allclose(np.stack(vs, -1), ss, atol=1e-12)
        pose, st = vp, vs


@pytest.mark.slow
def test_bench_command_writes_records(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--only", "planner", "--quick", "--json", str(out)]) == 0
    recs = json.loads(out.read_text())["benchmarks"]
    names = {r["name"] for r in recs}
    assert {"planner_dfl_step_n10", "planner_dfl_step_n1000",
            "planner_dfl_step_vs_scalar_n10", "planner_dfl_step_vs_scalar_n1000",
            "planner_dfl_step_numpy_n1000"} <= names
    for r in recs:
        assert set(r) == {"name", "value", "unit", "baseline", "ratio"}
        assert r["value"] > 0 and r["baseline"] > 0
        assert np.isclose(r["ratio"], r["value"] / r["baseline"])
    assert "planner_dfl_step_n1000" in capsys.readouterr().out
