"""The closed loop certified: ``closed-loop-roa`` and ``closed-loop-iss``.

Both claims are about ``paper-fig4``'s gains (Version 1; K_p = 1, K_d = 2, xi_min = 0.005,
wheel base 0.089 m, wheels at 0.3 m/s, dt = 0.05 s). The mathematics is in
:mod:`proofs.closed_loop`; this module builds the statements, runs the simulator and
compares. Like :mod:`analysis.claims_sim` it is added to the registry by name.

``closed-loop-roa`` (choices). No certificate can hold for every reference the planner can
produce: with ``paper-fig4``'s gains ``phi^r' = Omega + K_phi e_phi`` vanishes at ``e_phi =
-0.6 rad`` (``K_phi pi > Omega``), and with ``rho^r = R`` the reference stands still, where
the DFL is singular. So the statement is for a reference class: ``|rho^r - R| <= 0.05 m``
and ``|e_phi,i| <= 0.1 rad`` (the planner keeps it, :mod:`proofs.closed_loop`); every
``paper-fig4`` robot is in it some 30 s after its start. The statement is a recipe for the
level ``c`` of ``S_c = {z'(P (x) I)z <= c}`` (``P`` from the SDP, rounded to rationals):
the largest level meeting the speed, wheel and sampled-invariance conditions, times
``level_factor``; its flags say which conditions the recipe honours and which lower bound
of the reference speed it uses. Whatever the recipe, the check certifies the result
against the true conditions: the Lyapunov inequalities exactly (rationals), the level
conditions with interval arithmetic. Simulation: the controller, planner and unicycle of
``encircle_core`` (not the scenario loop, which cannot start a robot at a given tracking
error) for 3 robots, 4 trials of 3 robots each, from 12 deterministic directions on the
boundary of ``S_c``, 20 s; the measured ``V`` must stay in ``S_c``, under the certified
envelope ``s_{k+1} = sqrt(lam) s_k + D(s_k^2)``, with no wheel saturation and no ``xi``
clamp. Laser loop (``paper-fig4``, seed 0, 200 s): from the first step at which every
reference is in the class and every controller error (believed pose against the
reference) in ``S_c``, the errors must stay in ``S_c`` with no wheel saturating.

``closed-loop-iss`` (choices). Where localization errors enter this implementation: the
planner runs on the broadcast *reference* phases, so an estimate reaches Eq. (3) only as
the rotation of a neighbour's phase frame (the silent target's mutual localization;
none with a cooperating target, as in ``paper-fig4``), and the DFL acts on the believed
pose. Both channels are bounded (:mod:`proofs.closed_loop_iss`): ``eps_ref <= free +
gamma W_phase`` and ``eps_true <= eps_ref bound + 2 asin(E / (R - eps_rho))`` with ``E``
the free response of the true tracking error from the window's start (through ``P``) plus
``G_11 D_p + G_12 (D_v + h q)``, ``q = K_p |p_loc| + K_d |w_v| + u_max |theta_loc| + ff``
(sup over the window; ``D``, ``u_max`` at the level that holds the measured controller
errors; ``ff`` the feed-forward error when the heard rates are not exact). "After the
transient" is the window [60, 200) s, the free response from its start being part of the
bound. Runs: the ideal loop with constant injected errors (heard phases off by -0.02,
+0.02, +0.02 rad for robots 1-3, which reaches the peak-to-peak gain for n = 3; believed
positions 4 mm ahead/behind/ahead along the tangent) and the laser loop (its measured
estimation errors are the inputs; ``W_phase = 0``). The bound applies while the
reference is in the class, the controller errors in ``S_c`` and no wheel saturates: each
is checked, and a failure refutes.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np

from analysis.claims_sim import GROUP
from analysis.closed_loop_sim import (
    EPS_PHI,
    EPS_RHO,
    HORIZON,
    _scenario,
    boundary_states,
    laser_measurements,
    loop_measurements,
    quad,
    tracker_trial,
    window,
)
from proofs import closed_loop as cl
from proofs.registry import Claim, Result, mutant

N_TRIALS, N_ROBOTS = 4, 3


def loop_params(sc: Any = None, **over: float) -> cl.LoopParams:
    """:class:`proofs.closed_loop.LoopParams` of a scenario (default ``paper-fig4``) and the
    reference class of the module notes; ``over`` replaces fields."""
    sc = _scenario() if sc is None else sc
    pl, tr, rb = sc.planner, sc.tracker, sc.robot
    base = {"Kp": tr.Kp, "Kd": tr.Kd, "xi_min": tr.xi_min, "wheel_base": rb.wheel_base,
            "v_max": rb.max_wheel_speed, "R": pl.R, "K_rho": pl.K_rho, "K_phi": pl.K_phi,
            "Omega": pl.Omega, "eps_rho": EPS_RHO, "eps_phi": EPS_PHI, "h": sc.dt}
    base.update(over)
    return cl.LoopParams(**base)


@lru_cache(maxsize=8)
def shape(Kd_model: float) -> dict[str, Any] | None:
    """The SDP's ``S_1`` for the model with ``K_d = Kd_model`` (cached), rounded ``P``."""
    best = cl.sdp_shape(loop_params(), Kd_model)
    if best is None:
        return None
    Pf, P = cl.rational_P(best["Q"])
    return {**best, "P_fraction": Pf, "P": P}


@lru_cache(maxsize=4)
def _rb(p: cl.LoopParams) -> cl.RefBounds:
    return cl.reference_bounds(p)


@lru_cache(maxsize=1)
def certified_level() -> float:
    """The level of the original ``closed-loop-roa`` statement (cached for the ISS bound)."""
    p = loop_params()
    return cl.largest_level(shape(p.Kd)["P"], p, _rb(p))


def envelope(P: np.ndarray, c: float, steps: int, p: cl.LoopParams, rb: cl.RefBounds
             ) -> np.ndarray:
    """Certified bound on ``sqrt V_k`` from ``S_c``: ``s_0 = sqrt c``, ``s_{k+1} =
    sqrt(lam) s_k + D(s_k^2)`` (``D`` of :func:`proofs.closed_loop.level_conditions`,
    non-decreasing in the level, so ``z_k in S_{s_k^2}`` at every step)."""
    s = np.empty(steps + 1)
    s[0] = np.sqrt(c)
    sl = np.sqrt(p.lam)
    for k in range(steps):
        D = cl.level_conditions(P, s[k] ** 2, p, rb)["D"]
        s[k + 1] = min(s[k], sl * s[k] + D)
    return s


@lru_cache(maxsize=4)
def roa_simulation(c: float, Kd_model: float = 2.0) -> dict[str, Any]:
    """The boundary trials of the module notes at level ``c`` (cached: the mutants that
    certify nothing do not simulate)."""
    sh = shape(Kd_model)
    P = sh["P"]
    p = loop_params()
    rb = _rb(p)
    z0 = boundary_states(P, c, N_TRIALS * N_ROBOTS)
    runs = [tracker_trial(z0[i * N_ROBOTS:(i + 1) * N_ROBOTS]) for i in range(N_TRIALS)]
    V = np.concatenate([quad(P, r["z"]) for r in runs], axis=1)
    env = envelope(P, c, V.shape[0] - 1, p, rb)
    return {"V_over_c_max": float(V.max() / c),
            "sqrtV_over_envelope_max": float(np.max(np.sqrt(V) / env[:, None])),
            "sqrtV_end_over_sqrt_c": float(np.sqrt(V[-1].max() / c)),
            "envelope_end_over_sqrt_c": float(env[-1] / np.sqrt(c)),
            "saturated_steps": int(sum(r["saturated"].sum() for r in runs)),
            "clamped_steps": int(sum(r["clamped"].sum() for r in runs)),
            "peak_wheel_max": float(max(r["peak_wheel"].max() for r in runs)),
            "starts": z0.tolist()}


def exact_check_tightness(Pf: tuple[Any, ...], P: np.ndarray, p: cl.LoopParams
                          ) -> dict[str, Any]:
    """Whether :func:`proofs.closed_loop.lyapunov_exact` accepts exactly what ``P``
    certifies: the decay rate (half the least generalized eigenvalue of ``-(A'P + PA)``
    against ``P``) and the per-step contraction (the largest of ``F'PF`` against ``P``),
    computed in floats, must be accepted 0.1% inside and rejected 0.1% outside."""
    from scipy.linalg import eigh

    A, F = cl.tracker_matrices(p.Kp, p.Kd, p.h)
    rate = float(eigh(-(A.T @ P + P @ A), P, eigvals_only=True)[0]) / 2
    contraction = float(eigh(F.T @ P @ F, P, eigvals_only=True)[-1])

    def holds(alpha: float, lam: float, key: str) -> bool:
        return cl.lyapunov_exact(Pf, p.Kp, p.Kd, p.h, alpha, lam)[key]

    margin = 1e-3 * abs(rate)
    out = {"rate_P_certifies": rate, "contraction_P_certifies": contraction,
           "continuous_inside": holds(rate - margin, p.lam, "continuous_lyapunov"),
           "continuous_outside": holds(rate + margin, p.lam, "continuous_lyapunov"),
           "sampled_inside": holds(p.alpha, 1.001 * contraction, "sampled_lyapunov"),
           "sampled_outside": holds(p.alpha, 0.999 * contraction, "sampled_lyapunov")}
    out["ok"] = bool(out["continuous_inside"] and not out["continuous_outside"]
                     and out["sampled_inside"] and not out["sampled_outside"])
    return out


def _roa(a: Mapping[str, Any]) -> Result:
    p = loop_params()
    rb = _rb(p)
    sh = shape(float(a["Kd_sign"]) * p.Kd)
    methods = ("sdp", "exact-rational", "interval", "simulation")
    if sh is None:
        return Result("open", methods, {"sdp": "no quadratic certificate for the asserted "
                                               "error model (K_d sign {})".format(a["Kd_sign"])})
    P = sh["P"]
    rb_recipe = rb if a["reference_speed_floor"] == "class" else \
        cl.RefBounds(p.R * p.Omega, rb.v_hi, rb.a_hi, rb.g2, rb.G2)
    c = float(a["level_factor"]) * cl.largest_level(
        P, p, rb_recipe, speed_floor=bool(a["speed_positivity"]), sampled=bool(a["sampled"]))
    exact = cl.lyapunov_exact(sh["P_fraction"], p.Kp, p.Kd, p.h, p.alpha, p.lam)
    exact["reference_class_invariant"] = cl.class_invariant(p)
    cond = cl.level_conditions(P, c, p, rb)
    Q = np.linalg.inv(P)
    ev = {"level_c": c, "P": P.tolist(),
          "P_exact": [str(f) for f in sh["P_fraction"]], "alpha_1/s": p.alpha,
          "lambda_per_step": p.lam,
          "max_position_error_m": float(np.sqrt(c * Q[0, 0])),
          "max_velocity_error_m/s": float(np.sqrt(c * Q[1, 1])),
          "reference_bounds": rb.__dict__, "exact": exact,
          "conditions": {k: v for k, v in cond.items()},
          "reference_class": {"eps_rho_m": EPS_RHO, "eps_phi_rad": EPS_PHI}}
    ev["exact_check_tightness"] = exact_check_tightness(sh["P_fraction"], P, p)
    if not ev["exact_check_tightness"]["ok"]:
        # the exact check and P's float certificate disagree: neither can be trusted
        return Result("open", methods, ev)
    failed = [k for k, v in exact.items() if not v] + \
        [k for k in ("speed", "wheels", "sampled") if not cond[k][0]]
    if failed:
        return Result("refuted", methods, ev, counterexample={
            "failed_conditions": failed, "level_c": c, "P": ev["P"],
            "margins": {k: cond[k][1] for k in ("speed", "wheels", "sampled")},
            "rerun": "proofs.closed_loop.level_conditions(np.array(P), level_c, "
                     "analysis.claims_closed_loop.loop_params(), reference_bounds(...))"})
    sim = roa_simulation(c, float(a["Kd_sign"]) * p.Kd)
    ev["simulation"] = {k: v for k, v in sim.items() if k != "starts"}
    ok = (sim["V_over_c_max"] <= 1 + 1e-9 and sim["sqrtV_over_envelope_max"] <= 1 + 1e-9
          and sim["saturated_steps"] == 0 and sim["clamped_steps"] == 0)
    if not ok:
        return Result("refuted", methods, ev, counterexample={
            "rerun": "analysis.claims_closed_loop.roa_simulation(c)", "level_c": c,
            "starts": sim["starts"]})
    laser = _roa_laser(P, c)
    ev["laser_loop"] = laser
    if not (laser["entered"] and laser["V_over_c_max_after"] <= 1.0
            and laser["reference_in_class_after"] and laser["saturated_steps_after"] == 0):
        return Result("refuted", methods, ev, counterexample={
            "rerun": "analysis.claims_closed_loop._roa_laser(P, c)", "level_c": c,
            "P": ev["P"], **laser})
    return Result("proved", methods, ev)


# the injected errors of the ideal run (rad per robot column; m per robot column)
W_PHASE = (-0.02, 0.02, 0.02, 0.0)
W_POSE = (0.004, -0.004, 0.004, 0.0)
T_START = 60.0  # s: the window [T_START, HORIZON) of the ISS bound


@lru_cache(maxsize=2)
def _injected() -> Any:
    from analysis.closed_loop_sim import run_injected

    return run_injected(W_PHASE, W_POSE)


def iss_bound(me: dict[str, np.ndarray], a: Mapping[str, Any], W_ph: float,
              rotations: bool, K_phi: float | None = None) -> dict[str, Any]:
    """The bounds of :mod:`proofs.closed_loop_iss` on the reference and the true formation
    errors over the measured window ``me`` (:func:`loop_measurements`), with the statement
    ``a`` (gain factor, planner norm, tracker channel) and the heard-phase error bound
    ``W_ph``; ``rotations`` says whether the heard rates are exact (the tracker's
    feed-forward errs by ``rho |phi''|`` otherwise). Returns the bounds, the measured
    ratios and the assumption checks."""
    from proofs.closed_loop_iss import planner_gain, tracker_gains

    p = loop_params()
    rb = _rb(p)
    P = shape(p.Kd)["P"]
    Q = np.linalg.inv(P)
    c = certified_level()
    K_phi = p.K_phi if K_phi is None else K_phi
    fac = float(a["gain_factor"])
    n = int(np.median(me["n"]))
    gpl = planner_gain(n, K_phi, p.h, norm=a["planner_norm"])
    V_ctrl = np.nanmax(quad(P, me["z_ctrl"]), 1)
    level = float(np.nanmax(V_ctrl))
    assumptions = {"reference_in_class": bool(np.nanmax(me["rho_err"]) <= EPS_RHO
                                              and np.nanmax(me["e_phi"]) <= EPS_PHI),
                   "controller_error_in_S_c": level <= c,
                   "no_saturation": not me["saturated"].any()}
    cond = cl.level_conditions(P, min(level, c), p, rb)
    ff = (p.R + EPS_RHO) * 2 * K_phi ** 2 * float(np.nanmax(me["e_phi"])) if rotations else 0.0
    q_in = (p.Kp * np.nanmax(me["p_loc"]) + p.Kd * np.nanmax(me["w_vel"])
            + cond["u_max"] * np.nanmax(me["theta_loc"]) + ff)
    A, F = cl.tracker_matrices(p.Kp, p.Kd, p.h)
    tg = tracker_gains(F, P, p.lam)
    k = np.arange(len(me["t"]))
    free = np.sqrt(Q[0, 0] * np.nanmax(quad(P, me["z_true"][0]))) * np.sqrt(p.lam) ** k
    E = free + fac * (tg["G11"] * cond["D_p"] + tg["G12"] * (cond["D_v"] + p.h * q_in))
    d0 = me["delta_ref"][0][np.isfinite(me["delta_ref"][0])]
    decay = np.minimum(np.max(np.abs(d0)) if 1 - p.h * K_phi >= 0 else np.inf,
                       np.sqrt(n) * gpl["rho"] ** k * np.linalg.norm(d0))
    B_ref = decay + fac * gpl["gamma"] * W_ph
    B_true = B_ref + (2 * np.arcsin(np.minimum(1.0, E / (p.R - EPS_RHO)))
                      if a["tracker_channel"] else 0.0)
    r_ref, r_true = me["eps_ref"] / B_ref, me["eps_true"] / B_true
    return {"n": n, "gamma_planner": gpl["gamma"], "planner_norm": a["planner_norm"],
            "G11": tg["G11"], "G12": tg["G12"], "h_G12": p.h * tg["G12"],
            "W_phase_rad": W_ph, "P_loc_max_m": float(np.nanmax(me["p_loc"])),
            "theta_loc_max_rad": float(np.nanmax(me["theta_loc"])),
            "w_vel_max_m/s": float(np.nanmax(me["w_vel"])), "tracker_input_m/s2": q_in,
            "E_end_m": float(E[-1]), "bound_ref_end_rad": float(B_ref[-1]),
            "bound_true_end_rad": float(B_true[-1]),
            "eps_ref_end_rad": float(me["eps_ref"][-1]),
            "eps_true_end_rad": float(me["eps_true"][-1]),
            "eps_true_max_rad": float(np.nanmax(me["eps_true"])),
            "ratio_ref_max": float(np.nanmax(r_ref)), "ratio_true_max": float(np.nanmax(r_true)),
            "V_ctrl_over_c_max": level / c, "assumptions": assumptions,
            "window_s": [float(me["t"][0]), float(me["t"][-1])]}


@lru_cache(maxsize=2)
def _measured(kind: str) -> dict[str, np.ndarray]:
    """The ISS window's measurements of the injected or the laser run (cached: the
    mutants re-use them)."""
    if kind == "injected":
        return loop_measurements(_injected(), T_START, HORIZON)
    return window(laser_measurements(), T_START, HORIZON)


GAIN_NS = tuple(range(2, 13))
GAIN_HK = (0.005, 0.05, 0.25, 0.5)  # h K_phi: paper-fig4's, then across (0, 1/2]


def _gain_formula(expr: str) -> dict[str, Any]:
    """The asserted closed form of the planner's peak-to-peak gain against the computed
    one, for n in :data:`GAIN_NS` and ``h K_phi`` in :data:`GAIN_HK`."""
    import sympy as sp

    from proofs.closed_loop_iss import planner_gain

    sym = sp.Symbol("n", integer=True, positive=True)
    f = sp.sympify(expr, locals={"n": sym})
    worst = {"rel_err": 0.0}
    for n in GAIN_NS:
        want = float(f.subs(sym, n))
        for hk in GAIN_HK:
            got = planner_gain(n, hk / 0.05, 0.05)["gamma"]
            err = abs(got / want - 1) if want > 0 else float("inf")
            if err > worst["rel_err"]:
                worst = {"rel_err": err, "n": n, "h_K_phi": hk, "computed": got,
                         "formula": want}
    return worst


@lru_cache(maxsize=1)
def planner_gain_by_matrix_powers() -> dict[str, Any]:
    """:func:`proofs.closed_loop_iss.planner_gain` at ``paper-fig4``'s ``h K_phi``, n = 3..6,
    held to the l1 norm of the impulse response by direct matrix powers
    (:func:`~proofs.closed_loop_iss.planner_impulse_rows`) over its ``K`` steps and on
    until ``rho`` has decayed a thousandfold more: the truncated sum plus the tail bound
    must cover that sum (gamma is an upper bound) and exceed it by at most the tail."""
    from proofs.closed_loop_iss import planner_gain, planner_impulse_rows

    p = loop_params()
    rows = {}
    for n in range(3, 7):
        g = planner_gain(n, p.K_phi, p.h)
        steps = g["K"] + int(np.ceil(np.log(1e-3) / np.log(g["rho"])))
        direct = float(np.abs(planner_impulse_rows(n, p.K_phi, p.h, steps)).sum())
        rows[str(n)] = {"gamma": g["gamma"], "tail": g["tail"], "steps": steps,
                        "matrix_powers": direct,
                        "ok": bool(direct * (1 - 1e-14) <= g["gamma"]
                                   <= direct + g["tail"] + 1e-14 * direct)}
    return {"by_n": rows, "ok": all(r["ok"] for r in rows.values())}


def _iss(a: Mapping[str, Any]) -> Result:
    methods = ("circulant-dft", "l1-impulse-response", "simulation")
    powers = planner_gain_by_matrix_powers()
    if not powers["ok"]:
        # the bound's gamma is not the gain it names: no run can confirm the bound
        return Result("refuted", methods[:2], {"planner_gain_matrix_powers": powers},
                      counterexample={"failures": [{
                          "run": "planner gain", "detail": powers["by_n"],
                          "what": "not the impulse response's l1 norm by matrix powers"}],
                          "rerun": "analysis.claims_closed_loop."
                                   "planner_gain_by_matrix_powers()"})
    formula = _gain_formula(a["planner_gain"])
    inj = iss_bound(_measured("injected"), a, max(abs(w) for w in W_PHASE), rotations=True)
    las = iss_bound(_measured("laser"), a, 0.0, rotations=False)
    ev = {"gamma_planner_n3": inj["gamma_planner"], "h_G12": inj["h_G12"],
          "planner_gain_formula": {"asserted": a["planner_gain"], "worst": formula,
                                   "n": [GAIN_NS[0], GAIN_NS[-1]], "h_K_phi": GAIN_HK},
          "injected_ideal_loop": {**inj, "w_phase_rad": W_PHASE, "w_pose_m": W_POSE,
                                  "scenario": "paper-fig4, ideal + injected errors, seed 0"},
          "laser_loop": {**las, "scenario": "paper-fig4, laser, seed 0 (cooperating target: "
                                            "no heard-phase error)"}}
    # the reference channel meets its bound by construction (the injected heard-phase
    # errors are the extremal input, and the bound's free term starts at the measured
    # error): its ratio is a tightness figure. The verdict's margin is the true robots'
    # formation error against the full bound, which nothing makes equal.
    ev["verdict_ratio"] = {
        "quantity": "max over [60, 200) s of eps_true / (gamma W_phase + free + 2 asin(E / "
                    "(R - eps_rho))): the true robots' formation error, tracker included",
        "injected_ideal_loop": inj["ratio_true_max"], "laser_loop": las["ratio_true_max"],
        "reference_channel_tightness": {"injected_ideal_loop": inj["ratio_ref_max"],
                                        "laser_loop": las["ratio_ref_max"]}}
    bad = []
    for name, r in (("injected_ideal_loop", inj), ("laser_loop", las)):
        if not all(r["assumptions"].values()):
            bad.append((name, "assumption", r["assumptions"]))
        if r["ratio_ref_max"] > 1 + 1e-9 or r["ratio_true_max"] > 1:
            bad.append((name, "bound exceeded", {"ratio_ref_max": r["ratio_ref_max"],
                                                 "ratio_true_max": r["ratio_true_max"]}))
    if formula["rel_err"] > 1e-9:
        bad.append(("planner gain formula", "differs from the computed gain", formula))
    ev["planner_gain_matrix_powers"] = powers
    if bad:
        return Result("refuted", methods, ev, counterexample={
            "failures": [{"run": b[0], "what": b[1], "detail": b[2]} for b in bad],
            "rerun": "analysis.closed_loop_sim.run_injected(W_PHASE, W_POSE) / laser_run()",
            "window_s": [T_START, HORIZON]})
    return Result("confirmed", methods, ev)


_ROA_STATEMENT = {"level_factor": 1.0, "speed_positivity": True, "sampled": True,
                  "Kd_sign": 1, "reference_speed_floor": "class"}

CLAIMS = (
    Claim("closed-loop-roa", "Secs. 4 and 6 (DFL tracker with wheel saturation, sampled)",
          "the tracking error of every robot of the full loop, started in S_c = {z'(P (x) I)z "
          "<= c} while its reference is in the class (|rho^r - R| <= 0.05 m, |e_phi| <= 0.1 "
          "rad), stays in S_c with no wheel saturating and the DFL speed positive, and "
          "decays under the certified envelope: S_c is inside the region of attraction",
          _roa, _ROA_STATEMENT,
          (mutant("level 4x larger", level_factor=4.0),
           mutant("speed positivity dropped (the DFL speed taken as the reference's)",
                  speed_positivity=False),
           mutant("sampling ignored (the continuous tracker's level)", sampled=False),
           mutant("wrong K_d sign in the error model", Kd_sign=-1),
           mutant("reference speed floor R Omega (the splay state's) instead of the class's",
                  reference_speed_floor="splay")),
          {"n": "all n >= 1 (the tracking error of each robot does not depend on n)",
           "gains": "paper-fig4: K_p = 1, K_d = 2, xi_min = 0.005 m/s, b = 0.089 m, wheels "
                    "0.3 m/s, dt = 0.05 s; references with |rho^r - R| <= 0.05 m, |e_phi| <= "
                    "0.1 rad (R = 0.5 m, K_rho = K_phi = 0.1, Omega = 0.06)"},
          ("lyapunov-tracker",), cost=1.2, group=GROUP),
    Claim("closed-loop-iss", "Secs. 4 and 6 (localization error in the loop)",
          "the formation error of the full loop is input-to-state stable in the localization "
          "errors: after the transient, max_i |d_i - 2 pi/n| <= gamma W_phase + 2 asin(E / "
          "rho), gamma the peak-to-peak gain of the sampled Eq. (3) from heard-phase errors "
          "(circulant modes, l1 of the impulse response: floor(n^2/2)/n whatever h K_phi in (0, "
          "1/2], 4/3 for n = 3) and E the tracker's "
          "peak-to-peak response to the pose-estimate errors (h G_12 = 1/K_p)",
          _iss, {"gain_factor": 1.0, "planner_norm": "linf", "tracker_channel": True,
                 "planner_gain": "floor(n**2/2)/n"},
          (mutant("gains divided by 10", gain_factor=0.1),
           mutant("planner gain n/2 (right for even n only)", planner_gain="n/2"),
           mutant("H-infinity norm of the modes instead of the peak-to-peak gain",
                  planner_norm="hinf"),
           mutant("tracker channel dropped (formation error = the reference's)",
                  tracker_channel=False)),
          {"n": "n = 3 in simulation (paper-fig4 before the join); the gain formula for "
                "n = 2..12",
           "gains": "paper-fig4: K_phi = 0.1, dt = 0.05 (K_phi dt < 2/m_max), K_p = 1, "
                    "K_d = 2; the tracker inside the closed-loop-roa set"},
          ("closed-loop-roa",), cost=2.1, group=GROUP),
)


def _roa_laser(P: np.ndarray, c: float) -> dict[str, Any]:
    """The controller's tracking error in the laser loop against ``S_c``: from the first
    time every robot's reference is in the class and its error in ``S_c``, to 200 s."""
    me = laser_measurements()
    V = quad(P, me["z_ctrl"])
    inside = (np.nanmax(me["rho_err"], 1) <= EPS_RHO) & (np.nanmax(me["e_phi"], 1) <= EPS_PHI) \
        & (np.nanmax(V, 1) <= c) & (me["n"] >= 2)
    if not inside.any():
        return {"entered": False}
    k0 = int(np.flatnonzero(inside)[0])
    Vw = V[k0:]
    return {"entered": True, "t_in_s": float(me["t"][k0]),
            "V_over_c_max_after": float(np.nanmax(Vw) / c),
            "reference_in_class_after": bool(np.nanmax(me["rho_err"][k0:]) <= EPS_RHO
                                             and np.nanmax(me["e_phi"][k0:]) <= EPS_PHI),
            "saturated_steps_after": int(me["saturated"][k0:].sum()),
            "scenario": "paper-fig4, laser, seed 0, 0-200 s"}
