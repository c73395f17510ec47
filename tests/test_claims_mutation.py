"""Mutation testing of the claims: every claim's check consumes its asserted statement, so
each changed statement (a flipped sign, a wrong factor, rate or limit, a dropped or
weakened condition, a wrong n-domain) must change the verdict. A surviving mutant is a
check that could not have said otherwise. Also: the dependency graph and its cap."""

from __future__ import annotations

import pytest

from proofs.registry import (
    STRENGTH,
    Claim,
    Result,
    all_claims,
    cap_verdicts,
    check_graph,
    dependency_edges,
    mutant,
    mutation_score,
)


@pytest.fixture
def mutated(claims_with_mutants: list[dict]) -> list[dict]:
    """The session's run of every claim with its mutants (tests/conftest.py)."""
    return claims_with_mutants


def test_every_claim_has_mutants_and_none_survives(mutated: list[dict]) -> None:
    for rec in mutated:
        assert rec["status"] == "ok", (rec["id"], rec["evidence"])
        assert rec["mutants"], rec["id"]
        survivors = [m["change"] for m in rec["mutants"] if not m["killed"]]
        assert not survivors, (rec["id"], survivors)
        for m in rec["mutants"]:
            assert m["verdict"] != rec.get("uncapped_verdict", rec["verdict"])
    score = mutation_score(mutated)
    assert score["killed"] == score["mutants"] >= 2 * len(mutated)


def test_proved_claims_cover_all_n_and_rest_on_proved_claims(mutated: list[dict]) -> None:
    by_id = {r["id"]: r for r in mutated}
    for rec in mutated:
        assert "capped_by" not in rec, (rec["id"], rec.get("capped_by"))
        if rec["verdict"] == "proved":
            assert rec["scope"]["n"].startswith("all n"), rec["id"]
            for d in rec["depends_on"]:
                assert by_id[d]["verdict"] == "proved", (rec["id"], d)
        for d in rec["depends_on"]:
            if rec["verdict"] != "refuted":
                assert STRENGTH[rec["verdict"]] <= STRENGTH[by_id[d]["verdict"]], (rec["id"], d)


def test_dependency_graph_is_known_and_acyclic() -> None:
    claims = all_claims()
    check_graph(claims)
    ids = {c.id for c in claims}
    edges = dependency_edges(claims)
    assert edges and all(a in ids and b in ids for a, b in edges)


def _claim(cid: str, verdict: str, deps: tuple[str, ...] = ()) -> Claim:
    def check(a) -> Result:
        return Result(a["v"], ("test",), counterexample={"x": 1} if a["v"] in
                      ("refuted", "conditional") else None,
                      condition="c" if a["v"] == "conditional" else None)

    return Claim(cid, "test", "test", check, {"v": verdict},
                 (mutant("other", v="open" if verdict != "open" else "proved"),),
                 {"n": "all n", "gains": "none"}, deps)


def test_cap_lowers_a_claim_above_what_it_rests_on() -> None:
    from proofs.registry import run_claim

    recs = [run_claim(c) for c in (_claim("base", "confirmed"), _claim("weak", "conditional"),
                                   _claim("top", "proved", ("base",)),
                                   _claim("top2", "proved", ("weak",)),
                                   _claim("cx", "refuted", ("weak",)))]
    out = {r["id"]: r for r in cap_verdicts(recs)}
    assert out["top"]["verdict"] == "confirmed" and out["top"]["capped_by"] == ["base"]
    assert out["top2"]["verdict"] == "open" and out["top2"]["uncapped_verdict"] == "proved"
    assert out["cx"]["verdict"] == "refuted"  # a counterexample stands alone


def test_graph_rejects_cycles_and_unknown_ids() -> None:
    with pytest.raises(ValueError, match="cycle"):
        check_graph([_claim("a", "proved", ("b",)), _claim("b", "proved", ("a",))])
    with pytest.raises(ValueError, match="unknown"):
        check_graph([_claim("a", "proved", ("nope",))])


def test_a_claim_needs_mutants_that_change_something() -> None:
    with pytest.raises(ValueError, match="at least one mutant"):
        Claim("x", "s", "t", lambda a: Result("open", ()), {"v": 1}, (),
              {"n": "all n", "gains": "none"})
    with pytest.raises(ValueError, match="changes nothing"):
        Claim("x", "s", "t", lambda a: Result("open", ()), {"v": 1}, (mutant("same", v=1),),
              {"n": "all n", "gains": "none"})
