"""The verdict table of notebook ``00-tour``: which claims to run and how to show them.

Choice: in quick mode only :data:`QUICK_CLAIMS` run (each well under a second on one
core: statements across the paper with every kind of verdict); the others are listed with
their statements and "not run".
"""

from __future__ import annotations

from collections import Counter
from typing import Any

from proofs.registry import VERDICTS, all_claims, run_claims

__all__ = ["QUICK_CLAIMS", "claim_rows", "run_tour_claims", "verdict_counts"]

QUICK_CLAIMS = ("sec4-init-typo", "eq2-radius", "order-v1", "order-v2", "prop1", "prop3",
                "lemma", "prop3-eigen-relation", "prop3-smallest-eigenvalue", "sec5-initial",
                "sec5-sensing", "reference-collision-free", "footnote3-laplacian",
                "prop2-nhat")


def run_tour_claims(quick: bool) -> list[dict[str, Any]]:
    """Records of every claim: run (all, or :data:`QUICK_CLAIMS` in quick mode), the
    others with ``verdict = None``."""
    ran = {r["id"]: r for r in run_claims(QUICK_CLAIMS if quick else None)}
    out = []
    for c in all_claims():
        out.append(ran.get(c.id) or {"id": c.id, "source": c.source,
                                     "statement": c.statement, "verdict": None})
    return out


def claim_rows(records: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    """``(id, source, statement, verdict, condition)`` per claim; crashed checks say so."""
    rows = []
    for r in records:
        verdict = r["verdict"] if r["verdict"] is not None else "not run (quick mode)"
        if r.get("status") == "crashed":
            verdict = "CRASHED"
        rows.append((r["id"], r["source"], r["statement"], verdict, r.get("condition")))
    return rows


def verdict_counts(records: list[dict[str, Any]]) -> dict[str, int]:
    """How many claims got each verdict (in :data:`proofs.registry.VERDICTS` order)."""
    c = Counter(r["verdict"] for r in records if r["verdict"] is not None)
    return {v: c.get(v, 0) for v in VERDICTS}
