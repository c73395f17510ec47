"""`encircle bench --only verify`: cold, warm and serial runs of `encircle verify` (here on a
few claims), and a warm run that must take every record from the cache."""

from __future__ import annotations

import pytest

from analysis.bench import available
from analysis.bench import verify as vb


@pytest.mark.slow
def test_verify_bench_times_cold_warm_and_serial() -> None:
    assert available()["verify"] is vb
    recs = {r["name"]: r for r in vb.measure(["lemma", "eq2-radius", "sec4-ties"], "_t")}
    assert set(recs) == {"verify_cold_t", "verify_warm_t"}
    for r in recs.values():
        assert r["unit"] == "s" and r["value"] > 0 and r["baseline"] > 0
        assert abs(r["ratio"] - r["baseline"] / r["value"]) < 1e-12
    assert recs["verify_warm_t"]["baseline"] == recs["verify_cold_t"]["value"]


@pytest.mark.slow
def test_verify_bench_refuses_a_warm_run_that_computed(monkeypatch) -> None:
    real = vb._verify

    def uncached(argv, cache, out):
        wall, recs = real(argv, cache, out)
        return wall, [{k: v for k, v in r.items() if k != "cached"} for r in recs]

    monkeypatch.setattr(vb, "_verify", uncached)
    with pytest.raises(RuntimeError, match="warm run computed 1 record"):
        vb.measure(["lemma"])


@pytest.mark.slow
def test_verify_bench_reports_a_failing_run() -> None:
    with pytest.raises(RuntimeError, match="exited 2"):
        vb.measure(["no-such-claim"])
