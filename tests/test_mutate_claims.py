"""Verdicts recomputed from the code: a code mutant planted in the module a claim rests on
changes the claim's verdict (run as ``encircle mutate`` runs it, in a fresh process)."""

from __future__ import annotations

from typing import Any

import pytest

from analysis.commands.verify import SIM_CLAIMS
from analysis.mutate.mapping import ROOT
from analysis.mutate.operators import find_site
from analysis.mutate.runner import run_mutant
from proofs.registry import _run_check, all_claims


def _planted(rel: str, claim_id: str, operator: str, original: str, replacement: str,
             line_contains: str, nth: int | None = None) -> dict[str, Any]:
    claim = next(c for c in all_claims(SIM_CLAIMS) if c.id == claim_id)
    base = _run_check(claim, claim.asserted)
    site = find_site((ROOT / rel).read_text(), operator, original, replacement,
                     line_contains, nth)
    task = {"file": rel, "site": site.as_dict(), "claims": [claim_id], "tests": [],
            "numba": False, "test_timeout": 60.0,
            "baseline": {claim_id: {"verdict": base["verdict"], "seconds": 20.0}}}
    return run_mutant(task)


@pytest.mark.slow
def test_order_v2_sees_the_half_dropped_from_the_gap_flow_k_term() -> None:
    # the slip of the issue: phi_i' = f (a + b)/2 + K (a - b) makes the threshold K s >= 1/2;
    # the condition is now derived from the taps and held against the Appendix's C and D
    rec = _planted("proofs/ordering.py", "order-v2", "constant", "2", "1",
                   "return f * (d_ahead + d_behind) / 2 + K * (d_ahead - d_behind) / 2", nth=1)
    assert rec["replacement"] == "1" and rec["killed_by_claims"] == ["order-v2"]
    assert rec["claim_outcomes"] == {"order-v2": "conditional -> open"}


def test_order_v2_condition_and_counterexample_come_from_the_gap_flow() -> None:
    claim = next(c for c in all_claims() if c.id == "order-v2")
    rec = _run_check(claim, claim.asserted)
    th = rec["evidence"]["v2_threshold_f_over_K_phi"]
    assert th["derived_from_taps"] == ["1"] and th["gap_flow_metzler_n3"] == 1.0
    below, above = th["kernel_min_below_above"]
    assert below >= 0.0 > above
    assert rec["condition"].startswith("K_phi >= 1/s")
    gains = rec["counterexample"]["gains"]
    assert gains["K_phi"] * gains["s"] < 1.0 and rec["counterexample"]["t_cross"] > 0


def test_eq2_radius_refutes_a_diverging_flow_stated_with_a_negative_rate() -> None:
    claim = next(c for c in all_claims() if c.id == "eq2-radius")
    diverging = {**claim.asserted, "rhs": "K_rho*(rho - R)", "rate": "-K_rho"}
    rec = _run_check(claim, diverging)
    assert rec["verdict"] == "refuted"
    assert rec["evidence"]["rate_positive_under_gain_domain"] is False
    assert rec["counterexample"]["rho_r(t)"] > 50 * rec["counterexample"]["rho_0"]


@pytest.mark.slow
def test_eq2_radius_verdict_follows_its_check_code() -> None:
    rec = _planted("proofs/claims/kinematics.py", "eq2-radius", "arithmetic",
                   "(sol - limit) * sp.exp(rate * kin.t)",
                   "(sol - limit) / sp.exp(rate * kin.t)", "q = sp.simplify")
    assert rec["claim_outcomes"] == {"eq2-radius": "proved -> refuted"}


@pytest.mark.slow
def test_sec4_locality_code_sees_the_version_2_term_of_the_planner_changed() -> None:
    # Delta/s -> Delta*s in encircle_core's Eq. (4): no claim simulated Version 2 before
    rec = _planted("encircle_core/control/exosystems.py", "sec4-locality-code", "arithmetic",
                   "nb.delta / gains.s", "nb.delta * gains.s", "return nb.delta / gains.s")
    assert rec["claim_outcomes"] == {"sec4-locality-code": "confirmed -> refuted"}


def test_sec4_locality_derives_its_operators_from_the_gaps() -> None:
    claim = next(c for c in all_claims() if c.id == "sec4-locality")
    rec = _run_check(claim, claim.asserted)
    assert rec["verdict"] == "proved"
    assert rec["evidence"]["derived_from_gaps"]["equal_to_appendix_C_minus_1_and_D"] is True


def test_sec5_subnets_merge_derives_its_exceptional_team_size() -> None:
    claim = next(c for c in all_claims() if c.id == "sec5-subnets-merge")
    rec = _run_check(claim, claim.asserted)
    assert rec["verdict"] == "conditional" and rec["condition"].startswith("n >= 3")
    assert rec["counterexample"]["n"] == 2
    assert rec["counterexample"]["angle_between_target_and_neighbour"] == 0.0


@pytest.mark.slow
def test_sec5_subnets_merge_verdict_follows_its_occlusion_geometry() -> None:
    # Cauchy-Schwarz with the wrong sign finds no occluded team size: n = 2 would be proved
    rec = _planted("proofs/claims/paper_rest.py", "sec5-subnets-merge", "sign",
                   "dot**2 - p.dot(p) * norm2", "dot ** 2 + p.dot(p) * norm2", "eq = ")
    assert rec["claim_outcomes"] == {"sec5-subnets-merge": "conditional -> proved"}


def test_prop3_derives_its_mode_blocks_from_the_checked_error_dynamics() -> None:
    claim = next(c for c in all_claims() if c.id == "prop3")
    rec = _run_check(claim, claim.asserted)
    assert rec["verdict"] == "proved"
    ev = rec["evidence"]
    assert set(ev["steps_all_n"].values()) == {"0"}
    assert ev["mode_block(e_Omega,e_phi)"] == "[[0, K_Omega], [-m_k, -K_phi*m_k]]"
    assert ev["critical_mode_jordan"]["geometric"] == 1


@pytest.mark.slow
def test_prop3_verdict_follows_the_omega_rate_of_eq_5() -> None:
    # e_Omega' = K_Omega e_phi was never checked: the mode block was a literal matrix
    rec = _planted("proofs/claims/propositions.py", "prop3", "arithmetic", "KO * e_phi",
                   "KO / e_phi", "\"e_Omega'\": KO * e_phi")
    assert rec["claim_outcomes"] == {"prop3": "proved -> open"}


@pytest.mark.slow
def test_sec4_transient_is_conditional_only_while_the_singular_transient_reproduces() -> None:
    # the robot's velocity y' = y_d' - e' with the sign slipped never vanishes: no blow-up
    rec = _planted("proofs/dfl.py", "sec4-transient", "sign", "np.array([c, 0.0]) - de",
                   "np.array([c, 0.0]) + de", "yv = ")
    assert rec["claim_outcomes"] == {"sec4-transient": "conditional -> open"}
