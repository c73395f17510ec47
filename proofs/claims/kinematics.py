"""Claims of Sec. 4 on the unicycle model, flatness, DFL and Eq. (2).

Each check consumes the asserted formulas (sympy strings) and compares them with what is
derived from the Cartesian unicycle; a wrong formula is refuted at a point the check finds
(the first of a fixed list of test points where the two differ), a missing condition is
found as the zero set of a denominator.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import sympy as sp

from proofs import dfl
from proofs import kinematics as kin
from proofs.registry import Claim, Result, mutant

_LOC = {"rho": kin.rho, "gamma": kin.gamma, "phi": kin.phi, "v": kin.v, "omega": kin.omega,
        "r0": kin.r0, "r1": kin.r1, "r2": kin.r2, "p0": kin.p0, "p1": kin.p1, "p2": kin.p2,
        "R": kin.R, "K_rho": kin.K_rho, "rho_0": kin.rho0, "t": kin.t}
_POINTS = [sp.Rational(p, 7) for p in (3, 5, 11, 2, 13, 17, 9, 4, 6, 1)]


def _expr(text: str, **extra: sp.Expr) -> sp.Expr:
    return sp.sympify(text, locals={**_LOC, **extra})


def _witness(diff: sp.Expr, syms: list[sp.Symbol]) -> dict[str, float] | None:
    """The first test point (rotations of :data:`_POINTS`) where ``diff`` is nonzero."""
    for shift in range(len(_POINTS)):
        pt = {s: _POINTS[(i + shift) % len(_POINTS)] for i, s in enumerate(syms)}
        val = sp.N(diff.subs(pt))
        if val.is_number and abs(complex(val)) > 1e-12:
            return {str(s): float(v) for s, v in pt.items()}
    return None


@lru_cache(maxsize=1)
def _derived_model() -> dict[str, sp.Expr]:
    return kin.polar_model_derived()


def _printed_in_code() -> dict[str, str]:
    """Which entries of the code's printed model (:func:`proofs.kinematics.polar_model_paper`,
    the one the derivation notebook sets beside the derived model) differ from the model as
    the paper prints it (:data:`_PRINTED_POLAR`): ``{entry: code minus print}``."""
    code = kin.polar_model_paper()
    diffs = {k: sp.simplify(code[k] - _expr(_PRINTED_POLAR[k])) for k in _PRINTED_POLAR}
    return {k: str(d) for k, d in diffs.items() if d != 0}


def _kinematics_polar(a: Mapping[str, Any]) -> Result:
    der = _derived_model()
    diffs = {k: sp.simplify(der[k] - _expr(a[k])) for k in der}
    misprinted = _printed_in_code()
    ev = {"derived": {k: str(e) for k, e in der.items()},
          "paper": {k: str(a[k]) for k in der},
          "derived_minus_paper": {k: str(e) for k, e in diffs.items()},
          "code_printed_model_minus_print": misprinted}
    if misprinted:
        # the code's transcription of the print is what the notebook compares: a slip
        # there leaves nothing to judge the print by
        return Result("open", ("sympy",), ev)
    wrong = [k for k, d in diffs.items() if d != 0]
    if not wrong:
        return Result("proved", ("sympy",), ev)
    k = wrong[0]
    syms = sorted(diffs[k].free_symbols | _expr(a[k]).free_symbols, key=str)
    pt = _witness(diffs[k], syms)
    sub = {_LOC[s]: sp.nsimplify(v) for s, v in pt.items()}
    cx = {"quantity": k, "point": pt, "derived": float(der[k].subs(sub)),
          "paper": float(_expr(a[k]).subs(sub))}
    return Result("refuted", ("sympy",), ev, counterexample=cx)


def _flatness(a: Mapping[str, Any]) -> Result:
    # the code's flat map (flat_map_symbolic: the lambdified map flatness-code holds to the
    # runtime) must meet the polar model and the heading too, as check_flat_map computes
    code_residuals = {k: r for k, r in kin.check_flat_map().items() if r != "0"}
    if code_residuals:
        return Result("open", ("sympy",), {"code_flat_map_residuals": code_residuals})
    fm = {k: _expr(a[k]) for k in ("v", "gamma", "omega")}
    fm["theta"] = kin.p0 + sp.pi - fm["gamma"]
    der = _derived_model()
    rp = sp.Symbol("rp", positive=True)
    sub = {kin.rho: kin.r0, kin.gamma: fm["gamma"], kin.v: fm["v"], kin.omega: fm["omega"]}
    # along the flat map, the derived model must reproduce rho', phi' and gamma'
    dgam = sp.diff(fm["gamma"], kin.r0) * kin.r1 + sp.diff(fm["gamma"], kin.r1) * kin.r2 \
        + sp.diff(fm["gamma"], kin.p1) * kin.p2
    res = {"rho": kin.r1 - der["rho_dot"].subs(sub), "phi": kin.p1 - der["phi_dot"].subs(sub),
           "gamma": dgam - der["gamma_dot"].subs(sub)}
    vx = kin.r1 * sp.cos(kin.p0) - kin.r0 * kin.p1 * sp.sin(kin.p0)
    vy = kin.r1 * sp.sin(kin.p0) + kin.r0 * kin.p1 * sp.cos(kin.p0)
    res["theta_x"] = vx - fm["v"] * sp.cos(fm["theta"])
    res["theta_y"] = vy - fm["v"] * sp.sin(fm["theta"])
    res = {k: sp.simplify(sp.expand_trig(e).subs(kin.r0, rp)).subs(rp, kin.r0)
           for k, e in res.items()}
    den = sp.factor(sp.denom(sp.together(fm["omega"])))
    factors = [f for f, _ in sp.factor_list(den)[1] if not (f.subs(kin.r0, rp)).is_positive]
    excluded = [sp.factor(_expr(x)) for x in a["excluded"]]
    uncovered = [f for f in factors
                 if not any(sp.simplify(sp.rem(x, f, *sorted(f.free_symbols, key=str)[:1])) == 0
                            for x in excluded)]
    ev = {"map": {k: str(e) for k, e in fm.items()}, "residuals": {k: str(e) for k, e in
                                                                   res.items()},
          "omega_denominator": str(den), "singular_factors": [str(f) for f in factors],
          "excluded": list(a["excluded"]),
          "note": "two branches: v = +sqrt (used) and v = -sqrt with gamma + pi"}
    wrong = [k for k, e in res.items() if e != 0]
    if wrong:
        syms = sorted(res[wrong[0]].free_symbols, key=str)
        pt = _witness(res[wrong[0]], syms)
        return Result("refuted", ("sympy",), ev,
                      counterexample={"residual": wrong[0], "point": pt,
                                      "value": float(res[wrong[0]].subs(
                                          {_LOC[s]: v for s, v in pt.items()}))})
    if not uncovered:
        return Result("proved", ("sympy",), ev)
    # where the singular set meets the splay state of Eq. (1): rho = R, rho' = rho'' = 0
    Rv = sp.Rational(1, 2)
    splay = {kin.r0: Rv, kin.r1: 0, kin.r2: 0, kin.p2: 0}
    sols = sp.solve(uncovered[0].subs(splay), kin.p1)
    pt = {**splay, kin.p0: 0, kin.p1: sols[0]}
    cx = {"point": {str(k): float(v) for k, v in pt.items()}, "singular_factor": str(uncovered[0]),
          "v": str(fm["v"].subs(pt)),
          "omega": "/".join(str(x.subs(pt)) for x in sp.fraction(sp.together(fm["omega"]))),
          "why": "splay state with Omega = p1 = 0 (Prop. 1 allows any Omega): v^r = 0 and "
                 "omega^r = 0/0; Version 3 with mean(xi) = 0 has v^r -> 0 too"}
    return Result("conditional", ("sympy",), ev, counterexample=cx,
                  condition="v^r = sqrt(rho^r'^2 + (rho^r phi^r')^2) != 0 (the map and omega^r "
                            "have v^2 in the denominator)")


@lru_cache(maxsize=1)
def _dfl_derivations() -> tuple[dict, dict, dict]:
    """Cartesian and polar decoupling and the reversal run (cached: mutants reuse them)."""
    return dfl.cartesian_decoupling(), dfl.polar_decoupling(), dfl.reversal_singularity()


def _dfl(a: Mapping[str, Any]) -> Result:
    cart, pol, sing = _dfl_derivations()
    loc = {"u1": dfl.u1, "u2": dfl.u2, "theta": dfl.th, "xi": dfl.xi}
    law = sp.Matrix([sp.sympify(a["law_a"], locals=loc), sp.sympify(a["law_omega"], locals=loc)])
    residual = sp.simplify(cart["A"] * law - sp.Matrix([dfl.u1, dfl.u2]))
    ok = residual == sp.zeros(2, 1) and pol["residual"] == sp.zeros(2, 1)
    singular = sp.factor(cart["det"])
    excluded = [sp.sympify(x, locals=loc) for x in a["excluded"]]
    covered = any(sp.simplify(x - singular) == 0 for x in excluded)
    ev = {"cartesian_A": str(cart["A"].tolist()), "cartesian_det": str(cart["det"]),
          "asserted_law": str(law.T.tolist()), "residual": str(residual.T.tolist()),
          "polar_drift": str(pol["f"].T.tolist()), "polar_A": str(pol["A"].tolist()),
          "polar_det": str(pol["det"]), "polar_law": str(pol["law"].T.tolist()),
          "singular_set": f"{singular} = 0 (Cartesian det = xi; polar det = xi/rho)",
          "error_dynamics": "e'' + K_d e' + K_p e = 0: Hurwitz iff K_p, K_d > 0"}
    if not ok:
        wrong = [i for i in range(2) if residual[i] != 0]
        syms = sorted(residual[wrong[0]].free_symbols, key=str)
        pt = {str(s): v for s, v in zip(syms, (0.7, 0.3, -0.4, 1.1), strict=False)}
        val = residual[wrong[0]].subs({loc[k]: v for k, v in pt.items()})
        return Result("refuted", ("sympy",), ev,
                      counterexample={"point": pt, "component": ["u1", "u2"][wrong[0]],
                                      "A_law_minus_u": float(val)})
    if covered:
        return Result("proved", ("sympy",), ev)
    peaks = [p["max_abs_omega"] for p in sing["peaks"].values()]
    ev["omega_peaks_by_lateral_offset"] = peaks
    if all(b > 5 * x for x, b in zip(peaks, peaks[1:], strict=False)):
        return Result("conditional", ("sympy", "closed-form"), ev, counterexample=sing,
                      condition="exact linearization y'' = u and e'' + K_d e' + K_p e = 0 hold "
                                "iff xi(t) != 0 along the closed loop, i.e. y_d'(t) != e'(t) for "
                                "all t; tracking is global only on that set")
    return Result("open", ("sympy",), ev)


def _eq2(a: Mapping[str, Any]) -> Result:
    f = sp.Function("rho_r")
    rhs = _expr(a["rhs"], rho=f(kin.t))
    sol = sp.simplify(sp.dsolve(sp.Eq(f(kin.t).diff(kin.t), rhs), f(kin.t),
                                ics={f(0): kin.rho0}).rhs)
    limit, rate = _expr(a["limit"]), _expr(a["rate"])
    # |rho - L| = |q| exp(-rate t) with q free of t: converges to L exactly at that rate
    q = sp.simplify((sol - limit) * sp.exp(rate * kin.t))
    # a decay needs a positive rate under the gain domain (K_rho, R > 0): |q| exp(-rate t)
    # with rate <= 0 is no convergence at all (rho' = K_rho (rho - R) diverges)
    decays = bool(sp.simplify(rate).is_positive)
    exact = kin.t not in q.free_symbols and decays
    ev = {"dsolve": str(sol), "(rho - limit) exp(rate t)": str(q),
          "rate_positive_under_gain_domain": decays,
          "monotone": "rho^r - R = (rho_0 - R) exp(-K_rho t): no overshoot, sign kept",
          "positive": "rho^r is a convex combination of rho_0 > 0 and R > 0",
          "other_robots": "the right-hand side has no other robot's state"}
    if exact:
        return Result("proved", ("sympy",), ev)
    vals = {kin.rho0: 2, kin.R: 1, kin.K_rho: 1, kin.t: 5}
    cx = {"rho_0": 2.0, "R": 1.0, "K_rho": 1.0, "t": 5.0, "rho_r(t)": float(sol.subs(vals)),
          "asserted_bound": float((limit + (kin.rho0 - limit) * sp.exp(-rate * kin.t))
                                  .subs(vals))}
    return Result("refuted", ("sympy",), ev, counterexample=cx)


def _init_typo(a: Mapping[str, Any]) -> Result:
    rho0, phi0, gam0 = sp.symbols("rho_0 phi_0 gamma_0", real=True)
    loc = {"rho_0": rho0, "phi_0": phi0, "gamma_0": gam0}
    phi_r0 = sp.sympify(a["phi_r0"], locals=loc)
    rho_r0 = sp.sympify(a["rho_r0"], locals=loc)
    # initial reference position vs the robot's: |p^r(0) - p(0)|^2
    err2 = sp.simplify(sp.expand_trig((rho_r0 * sp.cos(phi_r0) - rho0 * sp.cos(phi0))**2
                                      + (rho_r0 * sp.sin(phi_r0) - rho0 * sp.sin(phi0))**2))
    ev = {"position_error_squared": str(err2),
          "exosystems": "Eqs. (3), (4), (6) all state phi^r(0) = phi^0; Eq. (2) rho^r(0) = rho^0"}
    if err2 == 0:
        return Result("proved", ("sympy",), ev)
    pt = _witness(err2, [rho0, phi0, gam0])
    sub = {loc[k]: sp.nsimplify(v) for k, v in pt.items()}
    return Result("refuted", ("sympy",), ev,
                  counterexample={**pt, "position_error": float(sp.sqrt(err2.subs(sub))),
                                  "reading": "rho^r, phi^r initialised at rho^0, phi^0"})


_FLAT = {"v": "sqrt(r1**2 + r0**2*p1**2)", "gamma": "atan2(r0*p1, -r1)",
         "omega": "(p1**3*r0**2 - p1*r0*r2 + 2*p1*r1**2 + p2*r0*r1)/(p1**2*r0**2 + r1**2)"}
#: the polar model as Sec. 4 prints it (the statement of kinematics-polar)
_PRINTED_POLAR = {"rho_dot": "-v*cos(gamma)", "gamma_dot": "sin(gamma)/rho - omega",
                  "phi_dot": "v*sin(gamma)/rho"}
CLAIMS = (
    Claim("kinematics-polar", "Sec. 4, polar unicycle model (Aicardi et al.)",
          "rho' = -v cos g, gamma' = sin(g)/rho - omega, phi' = v sin(g)/rho", _kinematics_polar,
          _PRINTED_POLAR,
          (mutant("gamma' with the factor v", gamma_dot="v*sin(gamma)/rho - omega"),
           mutant("gamma' with v, phi' written differently", gamma_dot="v*sin(gamma)/rho - omega",
                  phi_dot="v*rho*sin(gamma)/rho**2")),
          {"n": "any (one robot)", "gains": "none"}, cost=0.5, group="polar-kinematics"),
    Claim("flatness", "Sec. 4", "(rho, phi) are flat outputs: gamma, v, omega (and theta) follow "
          "algebraically from rho^r, phi^r and their derivatives", _flatness,
          {**_FLAT, "excluded": ()},
          (mutant("v != 0 assumed", excluded=("r1**2 + r0**2*p1**2",)),
           mutant("v with rho instead of rho^2", v="sqrt(r1**2 + r0*p1**2)"),
           mutant("gamma with the sign of rho' flipped", gamma="atan2(r0*p1, r1)")),
          {"n": "any (one robot)", "gains": "none"}),
    Claim("dfl", "Sec. 4 (Oriolo et al. 2002)", "DFL guarantees global exponential tracking of "
          "the reference trajectory", _dfl,
          {"law_a": "u1*cos(theta) + u2*sin(theta)",
           "law_omega": "(u2*cos(theta) - u1*sin(theta))/xi", "excluded": ()},
          (mutant("xi != 0 along the loop assumed", excluded=("xi",)),
           mutant("omega law with the sign flipped",
                  law_omega="(u1*sin(theta) - u2*cos(theta))/xi"),
           mutant("a law with cos and sin swapped", law_a="u1*sin(theta) + u2*cos(theta)")),
          {"n": "any (one robot)", "gains": "K_p > 0, K_d > 0"}, cost=1.2),
    Claim("eq2-radius", "Sec. 4, Eq. (2)", "rho^r converges exponentially to R for any initial "
          "condition and does not depend on other robots", _eq2,
          {"rhs": "K_rho*(R - rho)", "limit": "R", "rate": "K_rho"},
          (mutant("sign of the right-hand side flipped", rhs="K_rho*(rho - R)"),
           mutant("diverging: sign flipped, rate -K_rho", rhs="K_rho*(rho - R)",
                  rate="-K_rho"),
           mutant("limit 2R", limit="2*R"), mutant("rate 2 K_rho", rate="2*K_rho")),
          {"n": "all n (each robot alone)", "gains": "K_rho > 0, R > 0"}, cost=0.3),
    Claim("sec4-init-typo", "Sec. 4", "rho^r, phi^r are initialised at rho^0, gamma^0",
          _init_typo, {"rho_r0": "rho_0", "phi_r0": "gamma_0"},
          (mutant("phi^r(0) = phi^0", phi_r0="phi_0"),
           mutant("phi^r(0) = phi^0 + 2 pi", phi_r0="phi_0 + 2*pi")),
          {"n": "any (one robot)", "gains": "none"}),
)
