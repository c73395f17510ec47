"""closed-loop-roa and closed-loop-iss (analysis/claims_closed_loop.py): verdicts from
computation, every mutant killed, the simulator within the bounds, and each bound broken
when its assumption is."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from analysis import claims_closed_loop as m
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
    assert {"closed-loop-roa"} <= ids


def test_roa_proved_and_every_mutant_killed(roa_record: dict) -> None:
    assert roa_record["status"] == "ok"
    assert roa_record["verdict"] == "proved"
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
    run = m.tracker_trial(m.boundary_states(P, c, 3), seconds=10.0, Kd=0.3)
    assert m.quad(P, run["z"]).max() > 1.2 * c


def test_roa_bound_breaks_with_a_low_wheel_limit() -> None:
    """With wheels at 0.04 m/s (the reference alone needs up to 0.039 m/s plus the
    turning) the wheels saturate from the certified boundary and the certified envelope
    no longer holds."""
    p = m.loop_params()
    rb = m._rb(p)
    P = m.shape(p.Kd)["P"]
    c = cl.largest_level(P, p, rb)
    z0 = m.boundary_states(P, c, 3)
    run = m.tracker_trial(z0, seconds=10.0, v_max=0.04)
    assert run["saturated"].any()
    V = m.quad(P, run["z"])
    assert V.max() > 1.1 * c  # it leaves S_c
    env = m.envelope(P, c, run["z"].shape[0] - 1, p, rb)
    assert np.max(np.sqrt(V) / env[:, None]) > 1.0
    same = m.tracker_trial(z0, seconds=10.0)  # the same starts with the real wheels
    assert not same["saturated"].any() and m.quad(P, same["z"]).max() <= c * (1 + 1e-9)
