"""`encircle bench --only cli` times the command's start-up against an eager baseline."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from analysis.cli import main


@pytest.mark.slow
def test_cli_startup_bench_writes_records(tmp_path: Path) -> None:
    out = tmp_path / "b.json"
    assert main(["bench", "--only", "cli", "--quick", "--json", str(out)]) == 0
    recs = {r["name"]: r for r in json.loads(out.read_text())["benchmarks"]}
    assert set(recs) == {"cli_help_startup", "cli_scenarios_startup"}
    for r in recs.values():
        assert r["unit"] == "s" and r["value"] > 0 and r["baseline"] > 0
        assert abs(r["ratio"] - r["baseline"] / r["value"]) < 1e-12


def test_help_does_not_import_the_simulator() -> None:
    import subprocess
    import sys

    code = ("import sys; from analysis.cli import build_parser; build_parser(); "
            "heavy = [m for m in ('encircle_core.sim.simulate', 'matplotlib', 'sympy', "
            "'scipy', 'cvxpy', 'casadi', 'numba') if m in sys.modules]; print(heavy)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert res.stdout.strip() == "[]"
