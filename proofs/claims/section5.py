"""Sec. 5 conditions, the single-robot forcing remark (V3) and the steady state of Fig. 5."""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs import kinematics as kin
from proofs.reference import Case, sorted_flow
from proofs.registry import Claim, Result, mutant


def splay_bearings(n: int, Omega: float, R: float = 1.0) -> dict[str, float]:
    """Bearings (from the heading) and distances of the target and both neighbours at the splay.

    Heading from the flatness map at ``rho = R``, ``phi' = Omega``: ``theta = phi + pi - gamma``
    with ``gamma = atan2(R Omega, 0) = sign(Omega) pi/2``.
    """
    fm = kin.flat_map_numeric()
    phi = 2 * np.pi * np.arange(n) / n
    gam, _, _, th = fm(R, 0.0, 0.0, phi, Omega, 0.0)
    th = np.broadcast_to(th, (n,))
    pos = R * np.stack([np.cos(phi), np.sin(phi)], axis=1)

    def rel(p: np.ndarray) -> tuple[float, float]:
        d = p - pos[0]
        return float(np.angle(np.exp(1j * (np.arctan2(d[1], d[0]) - th[0])))), float(np.hypot(*d))

    tb, td = rel(np.zeros(2))
    sb, sd = rel(pos[1 % n])
    pb, pd = rel(pos[-1])
    return {"gamma": float(np.broadcast_to(gam, (n,))[0]), "target_bearing": tb,
            "target_dist": td, "succ_bearing": sb, "succ_dist": sd, "pred_bearing": pb,
            "pred_dist": pd}



def _sensing(a: Mapping[str, Any]) -> Result:
    R, eps = 1.0, 1e-3
    nn = sp.Symbol("n", positive=True)
    half_f = sp.lambdify((sp.Symbol("eps"),), sp.sympify(a["half_angle"]), "numpy")
    rad_f = sp.lambdify((nn, sp.Symbol("R")), sp.sympify(a["radius"], locals={"n": nn}), "numpy")
    half = float(half_f(eps))
    n_min = {"n >= 2": 2, "n >= 3": 3}[a["n_domain"]]
    rows, fails = {}, []
    for n in range(n_min, 41):
        radius = float(rad_f(n, R))
        for Om in (0.3, -0.3):
            b = splay_bearings(n, Om, R)
            ahead = "succ" if abs(b["succ_bearing"]) < abs(b["pred_bearing"]) else "pred"
            sees_t = abs(b["target_bearing"]) <= half and b["target_dist"] <= radius + 1e-12
            sees_a = abs(b[f"{ahead}_bearing"]) <= half and b[f"{ahead}_dist"] <= radius + 1e-12
            occluded = abs(b[f"{ahead}_bearing"] - b["target_bearing"]) < 1e-9 and \
                b[f"{ahead}_dist"] > b["target_dist"]
            rows[f"{n},{Om:+}"] = {"ahead": ahead, "target": sees_t, "neighbour": sees_a,
                                   "occluded_by_target": occluded}
            if not (sees_t and sees_a) or occluded:
                fails.append((n, Om))
    ahead_pos = {k: v["ahead"] for k, v in rows.items() if k.endswith("+0.3")}
    ev = {"checked": f"n = {n_min}..40, Omega = +-0.3, half-angle {a['half_angle']} at "
                     f"eps = 1e-3, radius {a['radius']}",
          "target_bearing": "+-pi/2 exactly: the eps > 0 is needed",
          "neighbour_ahead_for_Omega>0": sorted(set(ahead_pos.values())),
          "parenthetical": "the robot ahead (the one a frontal sector sees) is the successor when "
                           "Omega > 0 and the predecessor when Omega < 0: the paper's '(that is "
                           "actually the predecessor if Omega is positive)' is reversed",
          "Omega=0": "gamma^r is undefined (v^r = 0), the heading is not tangent: no guarantee",
          "failures": [list(f) for f in fails]}
    if not fails:
        return Result("confirmed", ("closed-form", "flatness-map"), ev)
    n0, om0 = fails[0]
    cx = {"n": n0, "R": R, "Omega": om0, "radius": float(rad_f(n0, R)), "half_angle": half,
          **splay_bearings(n0, om0, R)}
    if all(n == 2 for n, _ in fails):
        return Result("conditional", ("closed-form", "flatness-map"), ev,
                      condition="n >= 3 and Omega != 0; for n = 2 the other robot is on the "
                                "target's bearing, behind it (distance 2R > R): a range sensor "
                                "sees the target only", counterexample=cx)
    return Result("refuted", ("closed-form", "flatness-map"), ev, counterexample=cx)


def _initial(a: Mapping[str, Any]) -> Result:
    rho, Rs, K = sp.symbols("rho_r R K_rho", positive=True)
    rate = K * (Rs - rho)  # Eq. (2)
    # "all robots get closer": rho^r' <= 0 for all t; rho^r stays on the side of R it starts
    closer = sp.solve_univariate_inequality((rate <= 0).subs({Rs: 1, K: 1}), rho,
                                            relational=False)
    dom = {"rho0 >= R": sp.Interval(1, sp.oo), "any": sp.Interval.open(0, sp.oo),
           "rho0 < R": sp.Interval.open(0, 1)}[a["rho0_domain"]]
    ev = {"rho_r'": str(rate), "closer_iff_rho_r_in (R = 1)": str(closer),
          "cos_gamma_sign": "v^r cos(gamma^r) = -rho^r' = K_rho (rho^r - R): the target is in the "
                            "frontal half-plane iff rho^r >= R",
          "argument": "rho^r - R keeps its sign (eq2-radius), so rho^r >= R for all t iff "
                      "rho^0 >= R; then rho^r decreases monotonically and the range condition "
                      "is kept"}
    if dom.is_subset(closer):
        return Result("proved", ("sympy", "flatness-map"), ev)
    out = dom - closer
    rho0 = float(sp.Rational(1, 2) if out.contains(sp.Rational(1, 2)) else out.inf + 1)
    fm = kin.flat_map_numeric()
    Rv, kr, Om = 0.5, 1.0, 0.06
    r0 = rho0 * Rv
    drho = kr * (Rv - r0)
    gam, v, _, _ = fm(r0, drho, -kr * drho, 0.0, Om, 0.0)
    cx = {"version": 1, "R": Rv, "K_rho": kr, "Omega": Om, "rho0": r0, "phi0": 0.0,
          "rho_r'(0)": drho, "gamma_r0": float(gam), "v_r0": float(v),
          "target_bearing_deg": float(np.degrees(gam))}
    if dom.intersect(closer).is_empty:
        return Result("refuted", ("sympy", "flatness-map"), ev, counterexample=cx)
    return Result("conditional", ("sympy", "flatness-map"), ev,
                  condition="rho_i^0 >= R for every robot (reference level, ideal tracking)",
                  counterexample=cx)


@lru_cache(maxsize=1)
def _forcing_run() -> dict[str, Any]:
    n, target = 4, 0.06
    c = Case(3, tuple(2 * np.pi * np.arange(n) / n + 0.2 * np.sin(np.arange(n))),
             K_phi=1.0, K_Omega=0.5, xi=(target,) + (0.0,) * (n - 1))
    r = sorted_flow(c, 80.0, 1e-2)
    return {"n": n, "xi": list(c.xi), "final_rates": [float(x) for x in r["final_rates"]]}


def _single_forcing(a: Mapping[str, Any]) -> Result:
    from proofs import groupring as gr

    xj = sp.Symbol("xi_j", real=True)
    n = gr.n_pos
    # prop3: phi' -> mean(xi) = 1'xi / n; a single forcing is xi = xi_j e_1
    derived = sp.simplify(gr.ones_dot(xj * gr.vector({"e1": 1})) / n)
    asserted = sp.sympify(a["frequency"], locals={"xi_j": xj, "n": n})
    ev = {"derived_frequency": str(derived),
          "true_part": "any frequency is reachable from one robot (monotone in xi_j): a "
                       "prescribed Omega needs xi_j = n Omega",
          "ordering": "a large single forcing breaks the phase order (order-v3)"}
    if sp.simplify(asserted - derived) == 0:
        return Result("proved", ("sympy", "group-ring"), ev)
    run = _forcing_run()
    ev["sorted_planner_run"] = run
    cx = {"version": 3, "n": run["n"], "xi": run["xi"], "reached": run["final_rates"][0],
          "desired_Omega": run["xi"][0],
          "asserted": float(asserted.subs({xj: run["xi"][0], n: run["n"]}))}
    return Result("refuted", ("sympy", "sorted-planner"), ev, counterexample=cx)


def _fig5(a: Mapping[str, Any]) -> Result:
    n_, R = sp.symbols("n R", positive=True)
    Om = sp.Symbol("Omega", real=True)
    loc = {"n": n_, "R": R, "Omega": Om}
    chord = sp.sqrt((R - R * sp.cos(2 * sp.pi / n_))**2 + (R * sp.sin(2 * sp.pi / n_))**2)
    dist = sp.sympify(a["distance"], locals=loc)
    ss = kin.steady_state_flat()
    checks = {
        "chord^2 - asserted^2": sp.simplify(sp.expand_trig(chord**2 - dist**2)),
        "target_distance - asserted": sp.simplify(sp.sympify(a["target_distance"], locals=loc)
                                                  - R),
        "omega_r - asserted": sp.simplify(ss["omega"] - sp.sympify(a["angular_speed"],
                                                                   locals=loc))}
    ev = {k: str(v) for k, v in checks.items()}
    ev.update({"omega_r_at_splay": str(ss["omega"]), "v_r_at_splay": str(ss["v"]),
               "flatness_condition": "v^r = R |Omega| != 0 at the splay for Omega != 0: the "
                                     "flat map is regular there (flatness)",
               "dipole": "n = 2: 2 R sin(pi/2) = 1 m at R = 0.5 m, the paper's '1 m wide "
                         "dipole'"})
    if all(v == 0 for v in checks.values()):
        return Result("proved", ("sympy",), ev)
    vals = {n_: 3, R: sp.Rational(1, 2), Om: sp.Rational(3, 50)}
    cx = {"n": 3, "R": 0.5, "Omega": 0.06, "chord": float(chord.subs(vals)),
          "asserted_distance": float(dist.subs(vals)), "omega_r": float(ss["omega"].subs(
              {sp.Symbol("Omega", real=True): sp.Rational(3, 50)})),
          "asserted_angular_speed": float(sp.sympify(a["angular_speed"], locals=loc)
                                          .subs(vals))}
    return Result("refuted", ("sympy",), ev, counterexample=cx)


CLAIMS = (
    Claim("sec5-sensing", "Sec. 5, first condition", "at the splay state each robot detects the "
          "target and its successor if D_p is a frontal sector of angle >= pi + eps and radius "
          ">= max{R, 2R sin(pi/n)}", _sensing,
          {"half_angle": "(pi + eps)/2", "radius": "Max(R, 2*R*sin(pi/n))", "n_domain": "n >= 2"},
          (mutant("n-domain n >= 3", n_domain="n >= 3"), mutant("radius R only", radius="R"),
           mutant("half-angle pi/2 - 0.01 (eps < 0)", half_angle="pi/2 - 0.01 + 0*eps")),
          {"n": "n = 2..40 (enumerated)", "gains": "Omega = +-0.3, R = 1"}),
    Claim("sec5-initial", "Sec. 5, second condition", "after t = 0 all robots get closer to the "
          "target under (2), so target detection is kept throughout the task", _initial,
          {"rho0_domain": "any"},
          (mutant("initial radii >= R", rho0_domain="rho0 >= R"),
           mutant("initial radii < R", rho0_domain="rho0 < R")),
          {"n": "all n (each robot alone, Eq. (2))", "gains": "K_rho > 0, R > 0"},
          ("eq2-radius",)),
    Claim("prop3-single-forcing", "Sec. 4, after Prop. 3", "the common frequency can be regulated "
          "by acting on a single robot (xi_i = 0 for all but one); it is then xi_j / n (Prop. 3's "
          "average)", _single_forcing,
          {"frequency": "xi_j/n"},
          (mutant("frequency xi_j (the forcing itself)", frequency="xi_j"),
           mutant("frequency independent of xi_j", frequency="0")),
          {"n": "all n >= 1 (symbolic)", "gains": "K_phi, K_Omega > 0"}, ("prop3",)),
    Claim("fig5-steady-state", "Sec. 6, Figs. 4-5", "steady state: consecutive distance "
          "2R sin(pi/n), target distance R, angular speed Omega", _fig5,
          {"distance": "2*R*sin(pi/n)", "target_distance": "R", "angular_speed": "Omega"},
          (mutant("distance 2R sin(2 pi/n)", distance="2*R*sin(2*pi/n)"),
           mutant("distance R sin(pi/n)", distance="R*sin(pi/n)"),
           mutant("angular speed 2 Omega", angular_speed="2*Omega")),
          {"n": "all n >= 2 (symbolic)", "gains": "any R > 0, Omega != 0"}, ("prop1",), cost=0.6),
)
