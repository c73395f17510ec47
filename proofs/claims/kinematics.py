"""Claims of Sec. 4 on the unicycle model, flatness, DFL and Eq. (2)."""

from __future__ import annotations

import sympy as sp

from proofs import dfl
from proofs import kinematics as kin
from proofs.registry import Claim, Result


def _kinematics_polar() -> Result:
    der, pap = kin.polar_model_derived(), kin.polar_model_paper()
    diffs = {k: sp.simplify(der[k] - pap[k]) for k in der}
    ok_rho_phi = diffs["rho_dot"] == 0 and diffs["phi_dot"] == 0
    wrong_gamma = diffs["gamma_dot"] != 0
    pt = {kin.v: 2, kin.gamma: sp.pi / 2, kin.rho: 1, kin.omega: 0}
    ev = {"derived": {k: str(e) for k, e in der.items()},
          "paper": {k: str(e) for k, e in pap.items()},
          "derived_minus_paper": {k: str(e) for k, e in diffs.items()}}
    if ok_rho_phi and wrong_gamma:
        cx = {"v": 2.0, "gamma": float(sp.pi / 2), "rho": 1.0, "omega": 0.0,
              "gamma_dot_derived": float(der["gamma_dot"].subs(pt)),
              "gamma_dot_paper": float(pap["gamma_dot"].subs(pt))}
        return Result("refuted", ("sympy",), ev, counterexample=cx)
    return Result("proved" if not wrong_gamma else "open", ("sympy",), ev)


def _flatness() -> Result:
    res = kin.check_flat_map()
    fm = kin.flat_map_symbolic()
    exact = all(r == "0" for r in res.values())
    denom = sp.factor(sp.denom(sp.together(fm["omega"])))
    ss = kin.steady_state_flat()
    Om = sp.Symbol("Omega", real=True)
    v_at_rest = sp.simplify(ss["v"].subs(Om, 0))
    ev = {"map": {k: str(e) for k, e in fm.items()}, "residuals": res,
          "omega_denominator": str(denom), "splay_state": {k: str(e) for k, e in ss.items()},
          "note": "two branches: v = +sqrt (used) and v = -sqrt with gamma + pi"}
    if exact and v_at_rest == 0:
        cx = {"version": 1, "n": 3, "R": 0.5, "rho0": [0.5, 0.5, 0.5],
              "phi0": [0.0, 2.0944, 4.1888], "Omega": 0.0,
              "why": "splay state with Omega = 0 (Prop. 1 allows any Omega): rho^r' = phi^r' = 0, "
                     "v^r = 0 for all t and gamma^r = atan2(0, 0) is undefined; also Version 3 "
                     "with mean(xi) = 0 has v^r -> 0"}
        return Result("conditional", ("sympy",), ev, counterexample=cx,
                      condition="v^r = sqrt(rho^r'^2 + (rho^r phi^r')^2) != 0 (the map and omega^r "
                                "have v^2 in the denominator)")
    return Result("proved" if exact else "open", ("sympy",), ev)


def _dfl() -> Result:
    cart, pol = dfl.cartesian_decoupling(), dfl.polar_decoupling()
    ok = (cart["residual"] == sp.zeros(2, 1) and pol["residual"] == sp.zeros(2, 1))
    sing = dfl.reversal_singularity()
    peaks = [p["max_abs_omega"] for p in sing["peaks"].values()]
    unbounded = all(b > 5 * a for a, b in zip(peaks, peaks[1:], strict=False))
    ev = {"cartesian_A": str(cart["A"].tolist()), "cartesian_det": str(cart["det"]),
          "cartesian_law": str(cart["law"].T.tolist()),
          "polar_drift": str(pol["f"].T.tolist()), "polar_A": str(pol["A"].tolist()),
          "polar_det": str(pol["det"]), "polar_law": str(pol["law"].T.tolist()),
          "singular_set": "xi = 0 (Cartesian det = xi; polar det = xi/rho)",
          "linearization_exact": bool(ok)}
    if ok and unbounded:
        return Result("conditional", ("sympy", "closed-form"), ev, counterexample=sing,
                      condition="exact linearization y'' = u and e'' + K_d e' + K_p e = 0 hold "
                                "iff xi(t) != 0 along the closed loop, i.e. y_d'(t) != e'(t) for "
                                "all t; tracking is global only on that set")
    return Result("proved" if ok else "open", ("sympy",), ev)


def _eq2() -> Result:
    sol = kin.eq2_solution()
    closed = kin.R + (kin.rho0 - kin.R) * sp.exp(-kin.K_rho * kin.t)
    same = sp.simplify(sol - closed) == 0
    lim = sp.limit(sol, kin.t, sp.oo)
    ev = {"solution": str(closed), "dsolve": str(sol), "limit": str(lim),
          "monotone": "rho^r - R = (rho_0 - R) exp(-K_rho t): no overshoot, sign kept",
          "positive": "rho^r is a convex combination of rho_0 > 0 and R > 0"}
    ok = same and sp.simplify(lim - kin.R) == 0
    return Result("proved" if ok else "open", ("sympy",), ev)


def _init_typo() -> Result:
    rho0, phi0, gam0 = 1.0, 0.0, float(sp.pi / 2)
    err = float(sp.sqrt(2 * rho0**2 * (1 - sp.cos(phi0 - gam0))))
    ev = {"initial_position_error_if_phi_r0_is_gamma0": err,
          "exosystems": "Eqs. (3), (4), (6) all state phi^r(0) = phi^0; Eq. (2) rho^r(0) = rho^0"}
    if err > 0:
        return Result("refuted", ("closed-form",), ev,
                      counterexample={"rho0": rho0, "phi0": phi0, "gamma0": gam0,
                                      "position_error": err,
                                      "reading": "rho^r, phi^r initialised at rho^0, phi^0"})
    return Result("confirmed", ("closed-form",), ev)


CLAIMS = (
    Claim("kinematics-polar", "Sec. 4, polar unicycle model (Aicardi et al.)",
          "rho' = -v cos g, gamma' = sin(g)/rho - omega, phi' = v sin(g)/rho", _kinematics_polar),
    Claim("flatness", "Sec. 4", "(rho, phi) are flat outputs: gamma, v, omega (and theta) follow "
          "algebraically from rho^r, phi^r and their derivatives", _flatness),
    Claim("dfl", "Sec. 4 (Oriolo et al. 2002)", "DFL guarantees global exponential tracking of "
          "the reference trajectory", _dfl),
    Claim("eq2-radius", "Sec. 4, Eq. (2)", "rho^r converges exponentially to R for any initial "
          "condition and does not depend on other robots", _eq2),
    Claim("sec4-init-typo", "Sec. 4", "rho^r, phi^r are initialised at rho^0, gamma^0",
          _init_typo),
)
