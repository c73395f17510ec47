"""The verdict table of notebook ``00-tour``: which claims to run and how to show them.

Every claim of ``encircle verify`` is listed, the simulator's claims included (they are
added to the registry by name, :data:`analysis.commands.verify.SIM_CLAIMS`). Choice: in
quick mode only :data:`QUICK_CLAIMS` run (each well under a second on one core:
statements across the paper with every kind of verdict); in full mode every claim runs,
on a worker per CPU, records of unchanged code taken from the record cache as ``encircle
verify`` does (:mod:`proofs.record_cache`). A claim that did not run is named as not run.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

from analysis.commands.verify import SIM_CLAIMS
from proofs.registry import VERDICTS, all_claims, run_claims

__all__ = ["QUICK_CLAIMS", "claim_rows", "not_run", "run_tour_claims", "verdict_counts"]

QUICK_CLAIMS = ("sec4-init-typo", "eq2-radius", "order-v1", "order-v2", "prop1", "prop3",
                "lemma", "prop3-eigen-relation", "prop3-smallest-eigenvalue", "sec5-initial",
                "sec5-sensing", "reference-collision-free", "footnote3-laplacian",
                "prop2-nhat")


def run_tour_claims(quick: bool) -> list[dict[str, Any]]:
    """Records of every claim (simulator claims included), in registry order: run (all,
    or :data:`QUICK_CLAIMS` in quick mode), the others with ``verdict = None`` and
    ``not_run`` saying why."""
    if quick:
        ran = run_claims(QUICK_CLAIMS, extra=SIM_CLAIMS)
    else:
        from proofs.record_cache import RecordCache

        ran = run_claims(None, extra=SIM_CLAIMS, workers=None, cache=RecordCache())
    by_id = {r["id"]: r for r in ran}
    why = "quick mode" if quick else "no record"
    return [by_id.get(c.id) or {"id": c.id, "source": c.source, "statement": c.statement,
                                "verdict": None, "not_run": why}
            for c in all_claims(SIM_CLAIMS)]


def claim_rows(records: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    """``(id, source, statement, verdict, condition)`` per claim; crashed checks and
    claims not run say so."""
    rows = []
    for r in records:
        verdict = r["verdict"] if r["verdict"] is not None else \
            f"not run ({r.get('not_run', 'no record')})"
        if r.get("status") == "crashed":
            verdict = "CRASHED"
        rows.append((r["id"], r["source"], r["statement"], verdict, r.get("condition")))
    return rows


def not_run(records: list[dict[str, Any]]) -> list[str]:
    """The ids of the claims listed but not run."""
    return [r["id"] for r in records if r["verdict"] is None]


def verdict_counts(records: list[dict[str, Any]]) -> dict[str, int]:
    """How many claims got each verdict (in :data:`proofs.registry.VERDICTS` order)."""
    c = Counter(r["verdict"] for r in records if r["verdict"] is not None)
    return {v: c.get(v, 0) for v in VERDICTS}
