"""The verdict words mean one thing: refuted when false as printed for every admissible n,
conditional only on a condition the paper left out, confirmed under the paper's own
premise. Each verdict changed for that rests on code; breaking that code flips it."""

from __future__ import annotations

import dataclasses

import sympy as sp

from proofs import circulant as circ
from proofs import groupring as gr
from proofs.claims import paper_rest
from proofs.registry import all_claims, run_claim


def _verdict(cid: str) -> dict:
    return run_claim(next(c for c in all_claims() if c.id == cid))


def test_footnote4_is_refuted_for_every_admissible_n_and_holds_only_where_D_vanishes() -> None:
    rec = _verdict("footnote4-laplacian")
    assert rec["verdict"] == "refuted"
    assert rec["evidence"]["symmetric"] == {"n>=3": False, "n=2": True, "n=1": True}
    assert rec["evidence"]["admissible_n"].startswith("n >= 3")
    assert rec["counterexample"]["n"] == 3


def test_footnote4_flips_when_D_is_planted_as_zero(monkeypatch) -> None:
    monkeypatch.setattr(gr, "D", sp.Integer(0))
    assert _verdict("footnote4-laplacian")["verdict"] == "proved"


def test_appendix_identities_with_the_printed_D_are_refuted_for_every_admissible_n() -> None:
    rec = _verdict("appendix-identities")
    assert rec["verdict"] == "refuted"
    assert rec["evidence"]["holds_only_for_n"] == {"(C-I)g - Db = 0": [1, 2]}
    assert rec["counterexample"]["n"] == 3 and any(rec["counterexample"]["value"])


def test_appendix_identities_flip_when_the_admissible_n_are_miscomputed(monkeypatch) -> None:
    # C read literally equal to C for every n: n = 1, 2 become admissible, where the
    # identity holds, so the verdict turns conditional on n in [1, 2]
    monkeypatch.setattr(circ, "C_literal", circ.C)
    rec = _verdict("appendix-identities")
    assert rec["verdict"] == "conditional" and "[1, 2]" in rec["condition"]


def test_single_forcing_frequency_xi_over_n_is_proved() -> None:
    rec = _verdict("prop3-single-forcing")
    assert rec["verdict"] == "proved" and rec["asserted"]["frequency"] == "xi_j/n"


def test_single_forcing_flips_when_the_average_is_planted_wrong(monkeypatch) -> None:
    good = gr.ones_dot
    monkeypatch.setattr(gr, "ones_dot", lambda expr, n=gr.n_pos: 2 * good(expr, n))
    assert _verdict("prop3-single-forcing")["verdict"] == "refuted"


def test_v3_limit_cycle_is_confirmed_on_every_case_tried() -> None:
    rec = _verdict("v3-sampled-limit-cycle")
    assert rec["verdict"] == "confirmed" and "counterexample" not in rec
    cases = rec["evidence"]["per_case"]
    assert len(cases) == len(paper_rest.LIMIT_CYCLE_CASES["n"]) * len(
        paper_rest.LIMIT_CYCLE_CASES["K_Omega"])
    assert all(r["converges_below"] and r["bounded_oscillation_above"] for r in cases.values())


def test_v3_limit_cycle_flips_when_the_planner_halves_K_phi(monkeypatch) -> None:
    good = paper_rest.sorted_flow

    def halved(case, t_end, h):
        return good(dataclasses.replace(case, K_phi=case.K_phi / 2), t_end, h)

    monkeypatch.setattr(paper_rest, "sorted_flow", halved)
    paper_rest._v3_run.cache_clear()
    try:
        rec = _verdict("v3-sampled-limit-cycle")
    finally:
        paper_rest._v3_run.cache_clear()
    assert rec["verdict"] == "refuted"
    assert rec["counterexample"]["final_max_gap_error"] < 1e-3  # no cycle above the bound
