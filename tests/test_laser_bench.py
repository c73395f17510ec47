"""The laser benchmark runs and returns well-formed records (no timing asserted)."""

from __future__ import annotations

import math

import pytest

from analysis.bench import available


@pytest.mark.slow
def test_laser_bench_quick_records_are_well_formed():
    module = available()["laser"]
    recs = module.run(quick=True)
    names = {r["name"] for r in recs}
    assert "laser_scan_5robots_683beams" in names
    for r in recs:
        assert set(r) == {"name", "value", "unit", "baseline", "ratio"}
        assert r["value"] > 0 and r["baseline"] > 0
        assert math.isclose(r["ratio"], r["value"] / r["baseline"])
