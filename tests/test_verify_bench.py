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


def test_quick_mode_times_a_few_ungrouped_proofs_claims_and_full_mode_every_claim(
        monkeypatch) -> None:
    from proofs.registry import all_claims

    calls = []
    monkeypatch.setattr(vb, "measure", lambda ids=None, suffix="": calls.append((ids, suffix)))
    vb.run(quick=True)
    vb.run(quick=False)
    (quick_ids, quick_suffix), full = calls
    proofs = {c.id: c for c in all_claims()}
    assert quick_suffix == "_quick" and full == (None, "")
    assert set(quick_ids) <= set(proofs) and len(set(quick_ids)) >= 4
    assert len(quick_ids) <= len(proofs) // 5  # not every claim computed twice more
    assert all(proofs[i].group is None for i in quick_ids)  # spread over the workers
