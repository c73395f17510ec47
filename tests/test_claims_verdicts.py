"""Every claim of the paper runs, its computed verdict is pinned (a regression fails), and
its record carries the statement it checked, its scope and its dependencies."""

from __future__ import annotations

import json

import pytest

from analysis.commands.verify import claims_document, jsonable
from proofs.registry import VERDICTS, Claim, Result, all_claims, mutant, run_claim

REQUIRED = ("kinematics-polar", "flatness", "dfl", "eq2-radius", "prop1", "prop2", "prop3",
            "lemma", "appendix-circulant-definitions", "appendix-identities",
            "prop3-eigen-relation", "footnote3-laplacian", "footnote4-laplacian", "order-v1",
            "order-v2", "order-v3", "prop3-single-forcing", "sec5-sensing", "sec5-initial",
            "reference-collision-free", "fig5-steady-state")

EXPECTED = {
    "kinematics-polar": "refuted", "flatness": "conditional", "dfl": "conditional",
    "eq2-radius": "proved", "sec4-init-typo": "refuted",
    "lemma": "proved", "prop1": "proved", "prop2": "proved", "prop3": "proved",
    "prop3-block-order": "refuted", "prop3-eigen-relation": "conditional",
    "prop3-smallest-eigenvalue": "conditional", "prop2-nhat": "proved",
    "appendix-circulant-definitions": "refuted", "appendix-identities": "refuted",
    "circulant-spectra": "proved", "dft-block-reduction": "proved",
    "footnote3-laplacian": "conditional", "footnote4-laplacian": "refuted",
    "order-v1": "proved", "order-v2": "conditional", "order-v3": "refuted",
    "reference-collision-free": "conditional",
    "sec5-sensing": "conditional", "sec5-initial": "conditional",
    "prop3-single-forcing": "proved", "fig5-steady-state": "proved",
    "sec2-graphs": "conditional", "sec4-locality": "proved", "sec4-ties": "proved",
    "sec5-subnets-merge": "conditional", "sec6-laser-geometry": "conditional",
    "v3-sampled-limit-cycle": "confirmed", "sec4-transient": "conditional",
}


@pytest.fixture
def records(claims_with_mutants: list[dict]) -> dict[str, dict]:
    """The pinned claims' records from the session's run of every claim (tests/conftest.py)."""
    return {r["id"]: r for r in claims_with_mutants if r["id"] in EXPECTED}


def test_required_ids_present() -> None:
    ids = {c.id for c in all_claims()}
    assert set(REQUIRED) <= ids
    assert set(EXPECTED) <= ids


@pytest.mark.parametrize("cid", sorted(EXPECTED))
def test_verdict_pinned(records: dict[str, dict], cid: str) -> None:
    rec = records[cid]
    assert rec["status"] == "ok", rec["evidence"]
    assert rec["verdict"] in VERDICTS
    assert rec["verdict"] == EXPECTED[cid]
    assert "capped_by" not in rec, rec.get("capped_by")
    if rec["verdict"] in ("refuted", "conditional"):
        assert rec["counterexample"]
    if rec["verdict"] == "conditional":
        assert rec["condition"]


def test_records_are_valid_json_with_scope_and_dependencies(records: dict[str, dict]) -> None:
    doc = claims_document(list(records.values()))
    back = json.loads(json.dumps(doc, allow_nan=False))
    for rec in back["claims"]:
        assert {"id", "source", "statement", "methods", "verdict", "evidence", "scope",
                "depends_on", "asserted"} <= set(rec)
        assert set(rec["scope"]) == {"n", "gains"}
    assert all(len(e) == 2 for e in back["edges"])


def test_phase_counterexamples_have_documented_form(records: dict[str, dict]) -> None:
    import math

    for cid in ("order-v2", "order-v3"):
        cx = records[cid]["counterexample"]
        assert {"version", "n", "gains", "xi", "phi0", "Omega0", "t_cross"} <= set(cx)
        assert set(cx["gains"]) == {"K_phi", "Omega", "s", "K_Omega"}
        phi = cx["phi0"]
        assert len(phi) == cx["n"] == len(cx["xi"]) == len(cx["Omega0"])
        assert all(0 <= p < 2 * math.pi for p in phi)
        assert all(a < b for a, b in zip(phi, phi[1:], strict=False))
        assert cx["t_cross"] > 0


def test_no_verdict_is_a_literal_in_the_registry() -> None:
    for c in all_claims():
        assert callable(c.check)
        assert not hasattr(c, "verdict")


def test_a_check_that_ignores_its_statement_is_caught() -> None:
    """A check returning a fixed verdict passes the pin above but its mutants survive."""
    def lazy(a) -> Result:  # ignores ``a``: could not have said otherwise
        return Result("proved", ("nothing",))

    def honest(a) -> Result:
        return Result("proved" if a["rate"] == "K" else "open", ("compare",))

    kw = dict(source="test", statement="rate K", asserted={"rate": "K"},
              mutants=(mutant("rate 2K", rate="2*K"),), scope={"n": "all n", "gains": "K > 0"})
    lazy_rec = run_claim(Claim("lazy", check=lazy, **kw), mutants=True)
    honest_rec = run_claim(Claim("honest", check=honest, **kw), mutants=True)
    assert lazy_rec["verdict"] == honest_rec["verdict"] == "proved"
    assert [m["killed"] for m in lazy_rec["mutants"]] == [False]
    assert [m["killed"] for m in honest_rec["mutants"]] == [True]


def test_records_are_valid_json(records: dict[str, dict]) -> None:
    text = json.dumps({"claims": jsonable(list(records.values()))}, allow_nan=False)
    assert json.loads(text)["claims"]
