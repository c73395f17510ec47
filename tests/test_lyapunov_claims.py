"""The lyapunov-* claims run, and their verdicts follow from their evidence."""

from __future__ import annotations

import pytest

from proofs.registry import all_claims, run_claim

IDS = ("lyapunov-v1", "lyapunov-v2", "lyapunov-v3", "lyapunov-all-n-proof",
       "lyapunov-sampled-data",
       "lyapunov-l2gain", "lyapunov-tracker", "lyapunov-control-crosscheck")


@pytest.fixture(scope="module")
def records():
    claims = {c.id: c for c in all_claims()}
    return {i: run_claim(claims[i]) for i in IDS}


def test_all_present_and_ran(records):
    for i in IDS:
        assert records[i]["status"] == "ok", records[i]["evidence"]


@pytest.mark.parametrize("cid", ["lyapunov-v1", "lyapunov-v2", "lyapunov-v3"])
def test_version_claims_confirmed_with_residuals(records, cid):
    r = records[cid]
    assert r["verdict"] == "confirmed"
    ev = r["evidence"]
    assert ev["full_n5"]["rational"]["ok"] and ev["full_n5"]["numpy"]["lmi_max"] < 0
    assert 0.99 <= ev["reduced_n300"]["ratio"] <= 1.0
    assert ev["reduced_n300"]["blocks"]["lmi_max_rel"] < 0
    assert all(x["ok"] for x in ev["all_n"]["instances"].values())


def test_sampled_data_is_conditional_with_counterexample(records):
    r = records["lyapunov-sampled-data"]
    assert r["verdict"] == "conditional"
    assert r["counterexample"]["growth"] > 1e2
    assert "K_phi h < 2/m_max" in r["condition"]
    ev = r["evidence"]
    assert ev["v3_lower_bound_check"]["K_Omega_h2_equal_K_phi_h_plus"] > 1


def test_l2gain_monte_carlo_below_bound(records):
    ev = records["lyapunov-l2gain"]["evidence"]
    for v in (1, 2, 3):
        assert ev[f"v{v}_n6"]["mc_over_gamma"] <= 1 + 1e-3
    assert records["lyapunov-l2gain"]["verdict"] == "confirmed"


def test_alln_family_is_proved_exactly(records):
    assert records["lyapunov-all-n-proof"]["verdict"] == "proved"
    for v in (1, 2, 3):
        proof = records[f"lyapunov-v{v}"]["evidence"]["all_n"]["exact_proof"]
        assert proof["ok"] and proof["covers_sqrt2"]
        assert all(p["M_pd"] and p["Q_pd"] for p in proof["pieces"])


@pytest.mark.parametrize("version", [1, 2, 3])
def test_alln_rate_matches_exact_spectral_rate_at_sample_sizes(version):
    """The certified rate alpha(m), evaluated at the slowest mode m_1(n), against the exact
    spectral rate at sample team sizes (the proved check itself instantiates no n)."""
    from proofs.claims.lyapunov import CLAIMS
    from proofs.lyapunov import ring, symbolic

    claim = next(c for c in CLAIMS if c.id == "lyapunov-all-n-proof")
    g = ring.Gains(K_phi=1.0, Omega=0.06, s=10.0, K_Omega=0.25)
    rate = symbolic.parse_rate(claim.asserted[f"rate_v{3 if version == 3 else 12}"])
    rate = rate.subs({symbolic.K: g.K_phi, symbolic.KO: g.K_Omega})
    for n in (3, 50, 10**4):
        ratio = float(rate.subs(symbolic.m, float(ring.mode_m(n, 1)))) / ring.exact_rate(
            version, n, g)
        assert 0.0 < ratio <= 1.0 + 1e-9, (n, ratio)
