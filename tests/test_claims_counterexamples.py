"""Non-ordering counterexamples of the claims re-run with encircle_core's implementation."""

from __future__ import annotations

import numpy as np

from encircle_core.control.exosystems import PlannerGains, phase_rates
from encircle_core.control.flatness import flat_map
from encircle_core.control.ordering import ring_neighbours
from proofs.registry import all_claims, run_claim


def _record(cid: str) -> dict:
    """The claim's record for its asserted statement (what ``encircle verify`` reports)."""
    return run_claim(next(c for c in all_claims() if c.id == cid))


def _run_sorted(phi0, gains, xi, t_end, h):
    phi = np.array(phi0, float)
    Om = np.zeros(phi.size)
    for _ in range(int(round(t_end / h))):
        nb = ring_neighbours(phi)
        dphi, dOm = phase_rates(nb, Om, np.asarray(xi, float), gains)
        phi, Om = phi + h * dphi, Om + h * dOm
    return ring_neighbours(phi), dphi, Om


def test_single_forcing_reaches_xi_over_n_in_encircle_core() -> None:
    claim = next(c for c in all_claims() if c.id == "prop3-single-forcing")
    wrong = next(m for m in claim.mutants if m.overrides == {"frequency": "xi_j"})
    cx = claim.check(claim.statement_of(wrong)).counterexample
    n = cx["n"]
    gains = PlannerGains(version=3, R=0.5, K_rho=1.0, K_phi=1.0, K_Omega=0.5)
    phi0 = 2 * np.pi * np.arange(n) / n + 0.2 * np.sin(np.arange(n))
    nb, dphi, Om = _run_sorted(phi0, gains, cx["xi"], 80.0, 0.01)
    np.testing.assert_allclose(dphi, cx["desired_Omega"] / n, atol=1e-6)
    assert abs(dphi[0] - cx["desired_Omega"]) > 0.5 * cx["desired_Omega"]
    np.testing.assert_allclose(Om.mean(), 0.0, atol=1e-9)  # Omega^r's own average stays 0


def test_sorted_v2_planner_still_converges_after_the_crossing() -> None:
    cx = _record("order-v2")["counterexample"]
    g = cx["gains"]
    gains = PlannerGains(version=2, R=1.0, K_rho=1.0, K_phi=g["K_phi"], s=g["s"])
    nb, dphi, _ = _run_sorted(cx["phi0"], gains, [0.0] * cx["n"], 40.0, 0.005)
    np.testing.assert_allclose(nb.gap_ahead, 2 * np.pi / cx["n"], atol=1e-6)
    np.testing.assert_allclose(dphi, 2 * np.pi / (cx["n"] * g["s"]), atol=1e-5)


def test_sec5_initial_counterexample_target_behind_in_encircle_core() -> None:
    cx = _record("sec5-initial")["counterexample"]
    drho = cx["K_rho"] * (cx["R"] - cx["rho0"])
    ref = flat_map(np.array([cx["rho0"]]), np.array([drho]), np.array([-cx["K_rho"] * drho]),
                   np.array([cx["phi0"]]), np.array([cx["Omega"]]), np.array([0.0]))
    np.testing.assert_allclose(ref.gamma, cx["gamma_r0"], atol=1e-12)
    assert abs(ref.gamma[0]) > np.pi / 2 + 0.5  # target well outside any frontal half-plane


def test_sec5_sensing_n2_collinear_in_encircle_core() -> None:
    cx = _record("sec5-sensing")["counterexample"]
    ref = flat_map(np.array([cx["R"]] * 2), np.zeros(2), np.zeros(2), np.array([0.0, np.pi]),
                   np.array([cx["Omega"]] * 2), np.zeros(2))
    R = cx["R"]
    p0, p1 = np.array([R, 0.0]), np.array([-R, 0.0])  # the two robots of the splay state
    to_target, to_other = -p0, p1 - p0
    b_t = np.angle(np.exp(1j * (np.arctan2(to_target[1], to_target[0]) - ref.theta[0])))
    b_o = np.angle(np.exp(1j * (np.arctan2(to_other[1], to_other[0]) - ref.theta[0])))
    np.testing.assert_allclose(b_t, b_o, atol=1e-12)  # same bearing: occluded by the target
    np.testing.assert_allclose(b_t, cx["target_bearing"], atol=1e-12)
    assert np.linalg.norm(to_other) == 2 * np.linalg.norm(to_target) == 2 * cx["target_dist"]


def test_flatness_singular_case_rejected_or_degenerate() -> None:
    # the splay state with Omega = 0 gives v^r = 0, gamma^r undefined; encircle_core returns v = 0
    ref = flat_map(np.array([0.5]), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1),
                   np.zeros(1))
    assert ref.v[0] == 0.0
    rec = _record("flatness")
    assert rec["verdict"] == "conditional"
    assert rec["counterexample"]["point"]["p1"] == 0.0  # the computed singular point: Omega = 0
    assert rec["counterexample"]["omega"] == "0/0"
