"""The closed-loop claims checked on the simulator (analysis.claims_sim): the measured
recovery times and decay rates match the predictions, and each claim fails when its
statement is changed or its assumption broken (a gain outside the sampled domain)."""

from __future__ import annotations

import pytest

from analysis.claims_sim import CLAIMS
from proofs.registry import all_claims, check_graph, run_claim

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def records() -> dict[str, dict]:
    return {c.id: run_claim(c, mutants=True) for c in CLAIMS}


def test_sim_claims_confirmed_and_mutants_killed(records: dict[str, dict]) -> None:
    expected = {"sec6-prompt-recovery": "confirmed", "sec6-target-speed": "confirmed",
                # the rates hold in the ideal loop, not in the laser loop's last window
                "closed-loop-local": "conditional"}
    for cid, verdict in expected.items():
        rec = records[cid]
        assert rec["status"] == "ok", rec["evidence"]
        assert rec["verdict"] == verdict, rec.get("condition")
        live = [m["change"] for m in rec["mutants"] if not m["killed"]]
        # the phase mode is the slowest excited one only in laser windows, which decide the
        # condition, not the verdict: its doubled rate leaves the ideal windows unchanged
        assert rec["mutants"] and live == (
            ["phase rate of the unsampled mode doubled"] if cid == "closed-loop-local"
            else []), rec["mutants"]


def test_local_rate_matches_and_breaks_outside_the_sampled_domain(records: dict[str, dict]
                                                                  ) -> None:
    ev = records["closed-loop-local"]["evidence"]
    # every window of the ideal loop: the slowest fitted mode within 5% of the least rate;
    # the laser loop fitted in every window, one of them outside (the claim's condition)
    for loop in ("ideal_windows", "laser_windows"):
        for r in ev[loop]:
            for m in r["excited"]:
                assert r["modes"][m]["fit_points"] >= 20 and len(r["modes"][m]["band"]) == 2
    assert all(abs(r["ratio"] - 1) < 0.05 for r in ev["ideal_windows"]), ev["ideal_windows"]
    laser_off = [r for r in ev["laser_windows"] if abs(r["ratio"] - 1) >= 0.05]
    assert laser_off, ev["laser_windows"]
    assert f"at {laser_off[0]['event_time']:g} s" in records["closed-loop-local"]["condition"]
    # n = 3 before the join: the radius mode (K_rho = 0.1), not the phase mode (0.1506)
    first = ev["ideal_windows"][0]
    assert first["slowest"] == "radius" and first["predicted"] == pytest.approx(0.1)
    assert first["modes"]["phase"]["predicted"] == pytest.approx(0.1506, abs=1e-4)
    broken = [m for m in records["closed-loop-local"]["mutants"] if "outside" in m["change"]]
    assert broken and broken[0]["verdict"] == "refuted"


def test_local_rate_flips_when_the_radius_mode_is_not_fitted(monkeypatch) -> None:
    from analysis import formation_modes

    good = formation_modes.fit_mode

    def phase_gaps_only(t, E, mode, t_end):
        row = good(t, E, mode, t_end)
        return {**row, "rate": None} if mode == "radius" else row

    monkeypatch.setattr(formation_modes, "fit_mode", phase_gaps_only)
    claim = next(c for c in CLAIMS if c.id == "closed-loop-local")
    assert run_claim(claim)["verdict"] == "refuted"


def test_recovery_time_near_the_slowest_mode_prediction(records: dict[str, dict]) -> None:
    for r in records["sec6-prompt-recovery"]["evidence"]["windows"]:
        assert 0.8 < r["ratio"] < 1.1, r


def test_sim_claims_join_the_registry_graph() -> None:
    claims = all_claims(("analysis.claims_sim",))
    check_graph(claims)
    assert {"sec6-prompt-recovery", "closed-loop-local"} <= {c.id for c in claims}


def test_target_speed_breakdown_found_by_root_search(records: dict[str, dict]) -> None:
    ev = records["sec6-target-speed"]["evidence"]
    assert abs(ev["breakdown_ratio_simulated"] / ev["breakdown_ratio_asserted"] - 1) < 0.05
    assert ev["error_at_ratio_ok"] < 0.1 * 0.5  # the paper's 1/10: a 2% radial lag
