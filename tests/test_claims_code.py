"""Derivation meets implementation (analysis/claims_code.py): each derived expression agrees
with encircle_core at seeded points, and a slip planted on either side, through the mutate
import hook, refutes the claim that pairs them."""

from __future__ import annotations

import pytest

from analysis.claims_code import CLAIMS
from analysis.mutate.mapping import ROOT
from analysis.mutate.operators import find_site
from analysis.mutate.runner import run_against_claims
from proofs.registry import _run_check

BY_ID = {c.id: c for c in CLAIMS}


@pytest.mark.parametrize("cid", sorted(BY_ID))
def test_each_derivation_agrees_with_the_code_and_its_mutant_is_refuted(cid: str) -> None:
    claim = BY_ID[cid]
    rec = _run_check(claim, claim.asserted)
    assert rec["verdict"] == "confirmed", rec["evidence"]
    assert rec["evidence"]["points"] >= 20
    assert _run_check(claim, claim.statement_of(claim.mutants[0]))["verdict"] == "refuted"


def _slip(rel: str, cid: str, operator: str, original: str, replacement: str,
          line_contains: str, nth: int | None = None) -> dict:
    site = find_site((ROOT / rel).read_text(), operator, original, replacement,
                     line_contains, nth)
    return run_against_claims(rel, site, [cid])


@pytest.mark.slow
def test_omega_as_phi_dot_plus_gamma_dot_in_the_derived_flatness_map_refutes() -> None:
    rec = _slip("proofs/kinematics.py", "flatness-code", "sign", "p1 - dgam", "p1 + dgam",
                '"omega": sp.simplify(p1 - dgam)')
    assert rec["claim_outcomes"] == {"flatness-code": "confirmed -> refuted"}


@pytest.mark.slow
def test_half_dropped_from_the_k_term_of_the_derived_gap_flow_refutes() -> None:
    rec = _slip("proofs/ordering.py", "gap-flow-code", "constant", "2", "1",
                "return f * (d_ahead + d_behind) / 2 + K * (d_ahead - d_behind) / 2", nth=1)
    assert rec["claim_outcomes"] == {"gap-flow-code": "confirmed -> refuted"}


@pytest.mark.slow
def test_omega_sign_slipped_in_the_implemented_flatness_map_refutes() -> None:
    rec = _slip("encircle_core/control/flatness.py", "flatness-code", "sign",
                "dphi - dgamma", "dphi + dgamma", "omega = np.where")
    assert rec["claim_outcomes"] == {"flatness-code": "confirmed -> refuted"}


@pytest.mark.slow
def test_gain_slipped_in_the_implemented_dfl_refutes_the_tracker_matrix_pair() -> None:
    rec = _slip("encircle_core/control/dfl.py", "tracker-matrix-code", "arithmetic",
                "gains.Kp * (ref.x - x)", "gains.Kp / (ref.x - x)", "u1 = ")
    assert rec["claim_outcomes"] == {"tracker-matrix-code": "confirmed -> refuted"}
