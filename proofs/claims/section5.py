"""Sec. 5 conditions, the single-robot forcing remark (V3) and the steady state of Fig. 5."""

from __future__ import annotations

import numpy as np
import sympy as sp

from proofs import kinematics as kin
from proofs.reference import Case, sorted_flow
from proofs.registry import Claim, Result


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


def _sensing() -> Result:
    R, eps = 1.0, 1e-3
    half = (np.pi + eps) / 2
    rows, fails = {}, []
    for n in range(2, 41):
        radius = max(R, 2 * R * np.sin(np.pi / n))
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
    b2 = splay_bearings(2, 0.3, R)
    ahead_pos = {k: v["ahead"] for k, v in rows.items() if k.endswith("+0.3")}
    ev = {"checked": "n = 2..40, Omega = +-0.3, half-angle (pi + 1e-3)/2, "
                     "radius max(R, 2R sin pi/n)",
          "target_bearing": "+-pi/2 exactly: the eps > 0 is needed",
          "neighbour_ahead_for_Omega>0": sorted(set(ahead_pos.values())),
          "parenthetical": "the robot ahead (the one a frontal sector sees) is the successor when "
                           "Omega > 0 and the predecessor when Omega < 0: the paper's '(that is "
                           "actually the predecessor if Omega is positive)' is reversed",
          "Omega=0": "gamma^r is undefined (v^r = 0), the heading is not tangent: no guarantee",
          "failures": [list(f) for f in fails]}
    if fails and all(n == 2 for n, _ in fails):
        return Result("conditional", ("closed-form", "flatness-map"), ev,
                      condition="n >= 3 and Omega != 0; for n = 2 the other robot is on the "
                                "target's bearing, behind it (distance 2R > R): a range sensor "
                                "sees the target only",
                      counterexample={"n": 2, "R": R, "Omega": 0.3, **b2})
    return Result("proved" if not fails else "open", ("closed-form",), ev)


def _initial() -> Result:
    fm = kin.flat_map_numeric()
    R, kr, rho0, Om = 0.5, 1.0, 0.25, 0.06
    drho = kr * (R - rho0)
    gam, v, _, _ = fm(rho0, drho, -kr * drho, 0.0, Om, 0.0)
    s = sp.Symbol("rho_r", positive=True)
    Rs, K = sp.symbols("R K_rho", positive=True)
    cosg = sp.simplify(-(K * (Rs - s)))  # v cos(gamma) = -rho' ; sign of cos(gamma)
    ev = {"cos_gamma_sign": f"v^r cos(gamma^r) = -rho^r' = {cosg}: >= 0 iff rho^r >= R",
          "argument": "target bearing from the heading is gamma^r; inside a frontal sector of "
                      "half-angle pi/2 + eps/2 for all eps iff |gamma^r| <= pi/2 iff rho^r >= R, "
                      "and rho^r >= R for all t iff rho^0 >= R (Eq. 2); then rho^r decreases "
                      "monotonically so the range condition is kept",
          "robots_inside_move_out": "rho^0 < R => rho^r' > 0: 'all the robots will get "
                                    "closer' fails"}
    if abs(float(gam)) > np.pi / 2:
        return Result("conditional", ("flatness-map", "closed-form"), ev,
                      condition="rho_i^0 >= R for every robot (reference level, ideal tracking)",
                      counterexample={"version": 1, "R": R, "K_rho": kr, "Omega": Om,
                                      "rho0": rho0, "phi0": 0.0, "gamma_r0": float(gam),
                                      "v_r0": float(v), "target_bearing_deg":
                                      float(np.degrees(gam))})
    return Result("proved", ("closed-form",), ev)


def _single_forcing() -> Result:
    n, target = 4, 0.06
    runs = {}
    for label, x1 in (("xi1=Omega*", target), ("xi1=n*Omega*", n * target)):
        c = Case(3, tuple(2 * np.pi * np.arange(n) / n + 0.2 * np.sin(np.arange(n))),
                 K_phi=1.0, K_Omega=0.5, xi=(x1,) + (0.0,) * (n - 1))
        r = sorted_flow(c, 80.0, 1e-2)
        runs[label] = {"xi": list(c.xi), "final_rates": [float(x) for x in r["final_rates"]]}
    got = runs["xi1=Omega*"]["final_rates"][0]
    ev = {"formula": "phi_i^r' -> mean(xi) = xi_j / n (prop3)", "runs": runs,
          "true_part": "any frequency is reachable from one robot, monotonically in xi_j",
          "ordering": "a large single forcing breaks the phase order (order-v3)"}
    if abs(got - target / n) < 1e-6:
        return Result("conditional", ("sorted-planner", "closed-form"), ev,
                      condition="the common frequency is xi_j / n: a prescribed Omega needs "
                                "xi_j = n Omega, so the forcing robot must know n (not known a "
                                "priori, Sec. 4)",
                      counterexample={"version": 3, "n": n, "desired_Omega": target,
                                      "xi": runs["xi1=Omega*"]["xi"], "reached": got})
    return Result("open", ("sorted-planner",), ev)


def _fig5() -> Result:
    n_, R = sp.symbols("n R", positive=True)
    chord = sp.sqrt((R - R * sp.cos(2 * sp.pi / n_))**2 + (R * sp.sin(2 * sp.pi / n_))**2)
    diff = sp.simplify(sp.expand_trig(chord**2 - (2 * R * sp.sin(sp.pi / n_))**2))
    ss = kin.steady_state_flat()
    vals = {str(n): float(2 * 0.5 * np.sin(np.pi / n)) for n in (2, 3, 4)}
    ok = diff == 0 and sp.simplify(ss["omega"] - sp.Symbol("Omega", real=True)) == 0
    ev = {"chord^2 - (2R sin(pi/n))^2": str(diff), "omega_r_at_splay": str(ss["omega"]),
          "v_r_at_splay": str(ss["v"]),
          "fig4_values_R=0.5": {"consecutive_distance_m": vals, "target_distance_m": 0.5,
                                "angular_speed_rad_s": 0.06},
          "dipole": "n = 2: 2 R sin(pi/2) = 1 m, the paper's '1 m wide dipole'"}
    return Result("proved" if ok else "open", ("sympy",), ev)


CLAIMS = (
    Claim("sec5-sensing", "Sec. 5, first condition", "at the splay state each robot detects the "
          "target and its successor if D_p is a frontal sector of angle >= pi + eps and radius "
          ">= max{R, 2R sin(pi/n)}", _sensing),
    Claim("sec5-initial", "Sec. 5, second condition", "after t = 0 all robots get closer to the "
          "target under (2), so target detection is kept throughout the task", _initial),
    Claim("prop3-single-forcing", "Sec. 4, after Prop. 3", "the common frequency can be regulated "
          "by acting on a single robot (xi_i = 0 for all but one)", _single_forcing),
    Claim("fig5-steady-state", "Sec. 6, Figs. 4-5", "steady state: consecutive distance "
          "2R sin(pi/n), target distance R, angular speed Omega", _fig5),
)
