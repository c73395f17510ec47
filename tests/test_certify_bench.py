"""The certify benchmark runs and reports speed-ups in the bench's record format."""

from __future__ import annotations

from analysis.bench import available


def test_certify_bench_quick_runs_and_ratios_are_speedups():
    mod = available()["certify"]
    recs = mod.run(quick=True)
    names = {r["name"] for r in recs}
    assert {"certify-v1-full-n5", "certify-v1-reduced-n10", "certify-v1-alln-n300"} <= names
    for r in recs:
        assert set(r) == {"name", "value", "unit", "baseline", "ratio"}
        assert r["unit"] == "certificates/s" and r["value"] > 0
        if r["baseline"] is not None:
            assert r["ratio"] == r["value"] / r["baseline"]  # > 1 means faster
    assert any(r["baseline"] is None for r in recs if "reduced-n300" in r["name"])
