"""closed-loop-roa and closed-loop-iss (analysis/claims_closed_loop.py): verdicts from
computation, every mutant killed, the simulator within the bounds, and each bound broken
when its assumption is."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from analysis import claims_closed_loop as m
from analysis import closed_loop_sim as sim
from proofs import closed_loop as cl
from proofs.registry import all_claims, run_claim


def _claim(cid: str):
    return next(c for c in m.CLAIMS if c.id == cid)


@pytest.fixture(scope="module")
def roa_record() -> dict:
    return run_claim(_claim("closed-loop-roa"), mutants=True)


def test_registered_through_verify() -> None:
    from analysis.commands.verify import SIM_CLAIMS

    ids = {c.id for c in all_claims(SIM_CLAIMS)}
    assert {"closed-loop-roa", "closed-loop-iss"} <= ids


def test_roa_proved_at_the_paper_gains_lowered_by_the_audit_and_every_mutant_killed(
        roa_record: dict) -> None:
    # its check proves at the paper's gains; the audit, which cannot tell a statement at
    # fixed gains from gains sampled, sees K_p, K_d bound to numbers and lowers it
    assert roa_record["status"] == "ok"
    assert roa_record["unaudited_verdict"] == "proved"
    assert roa_record["verdict"] == "confirmed"
    assert any("(gain K" in k for k in roa_record["enumerated_n"])
    assert roa_record["mutants"] and all(mu["killed"] for mu in roa_record["mutants"])
    ev = roa_record["evidence"]
    assert all(ev["exact"].values())
    assert all(ev["conditions"][k][0] for k in ("speed", "wheels", "sampled"))


def test_roa_simulation_within_the_certificate(roa_record: dict) -> None:
    sim = roa_record["evidence"]["simulation"]
    assert sim["V_over_c_max"] <= 1 + 1e-9
    assert sim["sqrtV_over_envelope_max"] <= 1 + 1e-9
    assert sim["saturated_steps"] == 0 and sim["clamped_steps"] == 0
    assert sim["sqrtV_end_over_sqrt_c"] < 0.01  # it decays


def test_exact_lyapunov_check_rejects_a_wrong_matrix() -> None:
    p = m.loop_params()
    sh = m.shape(p.Kd)
    assert all(cl.lyapunov_exact(sh["P_fraction"], p.Kp, p.Kd, p.h, p.alpha, p.lam).values())
    # the same P for a slower tracker (K_d = 0.5) is no certificate at this alpha
    bad = cl.lyapunov_exact(sh["P_fraction"], p.Kp, 0.5, p.h, p.alpha, p.lam)
    assert not bad["continuous_lyapunov"]
    # an indefinite matrix is not positive
    assert not cl.lyapunov_exact((Fraction(1), Fraction(2), Fraction(1)), p.Kp, p.Kd, p.h,
                                 p.alpha, p.lam)["P_positive"]


def test_level_closed_form_is_the_boundary_of_the_conditions() -> None:
    p = m.loop_params()
    rb = m._rb(p)
    P = m.shape(p.Kd)["P"]
    top = cl.max_level(P, p, rb)
    assert cl.level_conditions(P, top, p, rb)["speed"][0]
    assert not cl.level_conditions(P, top * 1.001, p, rb)["speed"][0]


def test_roa_bound_breaks_with_a_gain_outside_the_domain() -> None:
    """The certificate is for K_d = 2; with K_d = 0.3 (an underdamped tracker) V is no
    Lyapunov function and trajectories from the boundary leave S_c."""
    p = m.loop_params()
    P = m.shape(p.Kd)["P"]
    c = cl.largest_level(P, p, m._rb(p))
    run = sim.tracker_trial(sim.boundary_states(P, c, 3), seconds=10.0, Kd=0.3)
    assert sim.quad(P, run["z"]).max() > 1.2 * c


def test_roa_bound_breaks_with_a_low_wheel_limit() -> None:
    """With wheels at 0.04 m/s (the reference alone needs up to 0.039 m/s plus the
    turning) the wheels saturate from the certified boundary and the certified envelope
    no longer holds."""
    p = m.loop_params()
    rb = m._rb(p)
    P = m.shape(p.Kd)["P"]
    c = cl.largest_level(P, p, rb)
    z0 = sim.boundary_states(P, c, 3)
    run = sim.tracker_trial(z0, seconds=10.0, v_max=0.04)
    assert run["saturated"].any()
    V = sim.quad(P, run["z"])
    assert V.max() > 1.1 * c  # it leaves S_c
    env = m.envelope(P, c, run["z"].shape[0] - 1, p, rb)
    assert np.max(np.sqrt(V) / env[:, None]) > 1.0
    same = sim.tracker_trial(z0, seconds=10.0)  # the same starts with the real wheels
    assert not same["saturated"].any() and sim.quad(P, same["z"]).max() <= c * (1 + 1e-9)


def test_roa_laser_loop_stays_in_the_set(roa_record: dict) -> None:
    laser = roa_record["evidence"]["laser_loop"]
    assert laser["entered"] and laser["t_in_s"] < 60.0
    assert laser["V_over_c_max_after"] <= 1.0
    assert laser["saturated_steps_after"] == 0


@pytest.fixture(scope="module")
def iss_record() -> dict:
    return run_claim(_claim("closed-loop-iss"), mutants=True)


def test_iss_confirmed_and_every_mutant_killed(iss_record: dict) -> None:
    assert iss_record["status"] == "ok"
    assert iss_record["verdict"] == "confirmed"
    assert iss_record["mutants"] and all(mu["killed"] for mu in iss_record["mutants"])


def test_iss_simulation_within_the_bound(iss_record: dict) -> None:
    for run in ("injected_ideal_loop", "laser_loop"):
        r = iss_record["evidence"][run]
        assert all(r["assumptions"].values())
        assert r["ratio_ref_max"] <= 1 + 1e-9 and r["ratio_true_max"] <= 1 + 1e-9
    inj = iss_record["evidence"]["injected_ideal_loop"]
    # the constant heard-phase errors reach the peak-to-peak gain: the bound is tight
    assert inj["eps_ref_end_rad"] == pytest.approx(4 / 3 * inj["W_phase_rad"], rel=1e-6)
    assert iss_record["evidence"]["laser_loop"]["P_loc_max_m"] > 0  # a real input


def test_iss_verdict_rests_on_a_ratio_with_margin(iss_record: dict) -> None:
    ratio = iss_record["evidence"]["verdict_ratio"]
    for run in ("injected_ideal_loop", "laser_loop"):
        assert ratio[run] == iss_record["evidence"][run]["ratio_true_max"]
        assert ratio[run] < 0.95  # not equal to its bound by construction
        # the reference channel is tight: the extremal input reaches its bound
        assert ratio["reference_channel_tightness"][run] == pytest.approx(1.0, abs=1e-6)


def test_iss_flips_when_the_tracker_gains_are_planted_too_small(monkeypatch) -> None:
    from proofs import closed_loop_iss

    good = closed_loop_iss.tracker_gains

    def small(*args, **kwargs):
        return {k: v / 10 if k in ("G11", "G12") else v for k, v in good(*args, **kwargs).items()}

    monkeypatch.setattr(closed_loop_iss, "tracker_gains", small)
    rec = run_claim(_claim("closed-loop-iss"))
    assert rec["verdict"] == "refuted"
    assert any(f["what"] == "bound exceeded" for f in rec["counterexample"]["failures"])


def test_planner_gain_by_modes_matches_matrix_powers() -> None:
    from proofs.closed_loop_iss import planner_gain, planner_impulse_rows

    for n in (3, 4, 5, 6):
        g = planner_gain(n, 0.1, 0.05)
        direct = np.abs(planner_impulse_rows(n, 0.1, 0.05, g["K"])).sum()
        assert g["gamma"] == pytest.approx(direct, rel=1e-9)
        assert g["gamma"] >= direct
    assert planner_gain(3, 0.1, 0.05)["gamma"] == pytest.approx(4 / 3, rel=1e-9)
    assert planner_gain(3, 0.1, 0.05, norm="hinf")["gamma"] == pytest.approx(
        1 / np.sin(np.pi / 3), rel=1e-9)
    # outside the sampled stability domain (K_phi dt > 2 / m_max = 4/3 for n = 3): no gain
    assert planner_gain(3, 30.0, 0.05)["gamma"] == np.inf


def test_tracker_gain_is_the_dc_gain_for_a_critically_damped_tracker() -> None:
    from proofs.closed_loop_iss import tracker_gains

    p = m.loop_params()
    _, F = cl.tracker_matrices(p.Kp, p.Kd, p.h)
    g = tracker_gains(F, m.shape(p.Kd)["P"], p.lam)
    assert p.h * g["G12"] == pytest.approx(1 / p.Kp, rel=1e-6)
    assert p.h * g["G11"] == pytest.approx(p.Kd / p.Kp, rel=1e-6)


def test_iss_bound_breaks_outside_the_sampled_domain() -> None:
    """K_phi = 30 (K_phi dt = 1.5 > 2 / m_max = 4/3 for n = 3): the sampled planner is
    unstable and the formation error leaves the nominal bound gamma W by far."""
    run = sim.run_injected(m.W_PHASE, m.W_POSE, K_phi=30.0, duration=30.0)
    me = sim.loop_measurements(run, 10.0, 30.0)
    nominal = 4 / 3 * 0.02
    assert np.nanmax(me["eps_ref"]) > 5 * nominal


def test_sampled_reference_curvature_matches_sympy() -> None:
    import sympy as sp

    s, K, R0, p1, p2, rk, ph0 = sp.symbols("s K R p1 p2 rho_k phi0")
    rho = R0 + (rk - R0) * sp.exp(-K * s)
    ph = ph0 + s * p1
    Phi = p1 + s * p2
    G = sp.Matrix([sp.diff(rho, s) * sp.cos(ph) - rho * Phi * sp.sin(ph),
                   sp.diff(rho, s) * sp.sin(ph) + rho * Phi * sp.cos(ph)])
    G2 = sp.diff(G, s, 2)
    cu = G2[0] * sp.cos(ph) + G2[1] * sp.sin(ph)
    cw = -G2[0] * sp.sin(ph) + G2[1] * sp.cos(ph)
    rng = np.random.default_rng(3)
    for _ in range(5):
        vals = {K: 0.1 + rng.random(), R0: 0.5, p1: rng.normal() * 0.1, p2: rng.normal() * 0.01,
                rk: 0.4 + 0.2 * rng.random(), ph0: rng.random() * 6, s: 0.05 * rng.random()}
        rho_s = float(rho.subs(vals))
        got = cl.g2_components(rho_s, vals[p1], vals[p2], vals[s], vals[K], vals[R0])
        assert got[0] == pytest.approx(float(cu.subs(vals)), rel=1e-9, abs=1e-12)
        assert got[1] == pytest.approx(float(cw.subs(vals)), rel=1e-9, abs=1e-12)


def test_reference_class_invariance_condition() -> None:
    assert cl.class_invariant(m.loop_params())
    assert not cl.class_invariant(m.loop_params(K_phi=30.0))  # h K_phi = 1.5 > 1
    assert not cl.class_invariant(m.loop_params(Omega=0.005))  # the rate can reach 0


def test_planner_gain_closed_form_over_n_and_gains() -> None:
    assert m._gain_formula("floor(n**2/2)/n")["rel_err"] < 1e-9
    bad = m._gain_formula("n/2")
    assert bad["rel_err"] > 0.01 and bad["n"] % 2 == 1


def test_roa_counterexample_reruns(roa_record: dict) -> None:
    """The 'level 4x larger' mutant is refuted with a counterexample whose level fails the
    certificate's conditions when they are evaluated again."""
    claim = _claim("closed-loop-roa")
    wrong = next(mu for mu in claim.mutants if mu.change == "level 4x larger")
    res = claim.check(claim.statement_of(wrong))
    assert res.verdict == "refuted"
    cx = res.counterexample
    p = m.loop_params()
    again = cl.level_conditions(np.array(cx["P"]), cx["level_c"], p, cl.reference_bounds(p))
    assert any(not again[k][0] for k in cx["failed_conditions"])
