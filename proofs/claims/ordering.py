"""Phase ordering along whole trajectories (closing remark of the Appendix) and Sec. 7.

Versions 1-2: the gaps obey ``d' = G d`` with the circulant ``G = K_phi (C - I) + f D``
(:mod:`proofs.ordering`, constants cancel for every n). ``G`` Metzler (both off-diagonal
taps ``(K_phi +- f)/2 >= 0``) with zero row sums gives ``exp(G t) >= 0`` row-stochastic, so
``min_i d_i`` never decreases: the order is kept for every n. Whether the taps are
nonnegative is decided symbolically under the asserted gain domain and condition (a
condition ``lhs >= rhs`` is used as ``lhs = rhs + u`` with a slack ``u >= 0``). When it
fails the check builds the crossing from the boundary point of the simplex and finds its
time on the exact flow.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs import ordering as od
from proofs.reference import TWO_PI, Case, gaps
from proofs.registry import Claim, Result, mutant

Ks, ss = sp.symbols("K_phi s", real=True)


def _taps(version: int) -> dict[str, sp.Expr]:
    taps = od.gap_matrix_taps()
    f_val = 0 if version == 1 else 1 / ss
    return {k: sp.simplify(v.subs({od.K: Ks, od.f: f_val})) for k, v in taps.items()}


def _nonnegative(expr: sp.Expr, domain: str, condition: str | None) -> bool:
    """``expr >= 0`` for every gain in the domain (``K_phi`` positive/nonnegative/real,
    ``s > 0``) and the optional condition ``lhs >= rhs``."""
    K = {"positive": sp.Symbol("K_phi", positive=True),
         "nonnegative": sp.Symbol("K_phi", nonnegative=True),
         "real": sp.Symbol("K_phi", real=True)}[domain]
    s = sp.Symbol("s", positive=True)
    e = expr.subs({Ks: K, ss: s})
    if condition:
        rel = sp.sympify(condition, locals={"K_phi": K, "s": s})
        u = sp.Symbol("u", nonnegative=True)
        var = K if rel.lhs.has(K) else s
        sol = sp.solve(sp.Eq(rel.lhs - rel.rhs, u), var)
        if not sol:
            return False
        e = e.subs(var, sol[0])
        s2 = sp.Symbol("s2", positive=True)
        e = e.subs(s, s2)
    return bool(sp.simplify(e).is_nonnegative)


@lru_cache(maxsize=16)
def _crossing(case: Case, t_end: float) -> dict[str, Any]:
    """:func:`proofs.ordering.crossing_record`, cached (cases are frozen and hashable)."""
    return od.crossing_record(case, t_end)


@lru_cache(maxsize=1)
def _v3_thresholds() -> dict[str, Any]:
    ratios = {n: od.v3_ratio_threshold(n, iters=18) for n in (4,)}
    return {str(k): (v if np.isfinite(v) else "none") for k, v in ratios.items()}


def _initial_order(case: Case) -> dict[str, Any]:
    """Whether a counterexample starts from a valid initial order in the form the crossing
    search parametrises (:func:`proofs.ordering.phases_from_free`: phases increasing from 0
    below 2 pi, their gaps a softmax of free variables): the free-variable phases of the
    case's own gaps must give back its phases, and they must increase from 0 below 2 pi."""
    phi0 = np.asarray(case.phi0, dtype=float)
    free = np.asarray(od.phases_from_free(np.log(gaps(phi0))))
    err = float(np.max(np.abs(free - phi0)))
    ok = bool(err <= 1e-12 and free[0] == 0.0 and np.all(np.diff(free) > 0)
              and free[-1] < TWO_PI)
    return {"ok": ok, "free_variable_phases_minus_case": err}


def _order(a: Mapping[str, Any]) -> Result:
    version = int(a["version"])
    taps = _taps(version)
    ok_succ = _nonnegative(taps["succ"], a["K_phi"], a["condition"])
    ok_pred = _nonnegative(taps["pred"], a["K_phi"], a["condition"])
    row_sum = sp.simplify(taps["row_sum"]) == 0
    ev = {"gap_flow": "d' = G d, G = K_phi (C - I) + f D (f = 0 for Version 1; constants "
                      "cancel for all n)",
          "taps": {k: str(v) for k, v in taps.items()}, "row_sum_zero": bool(row_sum),
          "taps_nonnegative_under_domain": {"succ": ok_succ, "pred": ok_pred},
          "argument": "Metzler + zero row sums => exp(G t) >= 0 row-stochastic => "
                      "min_i d_i(t) >= min_i d_i(0) > 0 for every t and n; if a tap is "
                      "negative at the boundary point d = 2 pi e_{i-1}, d_i' < 0",
          "n<=2": "for n = 2 the taps add up to K_phi: the order is kept whenever K_phi >= 0"}
    methods = ("sympy", "metzler", "expm")
    if not row_sum:
        return Result("open", methods, ev)
    if ok_succ and ok_pred:
        return Result("proved", methods, ev)
    # a crossing: gains in the domain with a negative tap, exact flow from the boundary
    if not ok_pred and ok_succ and version == 2:
        ratio = _v2_threshold(taps, ev)
        if ratio is None:
            return Result("open", methods, ev)
        # f / K_phi four times the derived threshold: K_phi = 0.5, s = 1/(4 ratio K_phi)
        case = od.v2_counterexample(n=3, kphi=0.5, s=float(1 / (4 * ratio * sp.Rational(1, 2))))
        bound = sp.nsimplify(1 / ratio)
        cond = f"K_phi >= {bound}/s (i.e. K_phi s >= {bound}), or n <= 2"
    else:
        kphi = -0.5 if a["K_phi"] == "real" else 0.0
        case = Case(version, (0.0, 0.25, 0.5), K_phi=kphi, Omega=0.3, s=0.5)
        cond = "K_phi >= 0"
    ev["initial_order"] = _initial_order(case)
    if not ev["initial_order"]["ok"]:
        return Result("open", methods, ev)
    rec = _crossing(case, 10.0)
    if rec["t_cross"] is None:
        return Result("open", methods, ev)
    return Result("conditional", methods, ev, condition=cond, counterexample=rec)


def _v2_threshold(taps: dict[str, sp.Expr], ev: dict[str, Any]) -> sp.Expr | None:
    """The ratio ``f / K_phi`` (``f = 1/s``) above which the derived predecessor tap is
    negative, checked against the gap flow built from the Appendix's C and D (not the
    derived taps): its Metzler threshold (:func:`proofs.ordering.v2_metzler_threshold`)
    must equal it, and its kernel ``exp(G t)`` must stay nonnegative just below and turn
    negative just above (n = 3). None (the verdict stays open) when the derivation and
    the flow disagree, so a slip in either shows."""
    r = sp.Symbol("r", positive=True)
    K = sp.Symbol("K_phi", positive=True)
    pred = sp.simplify(taps["pred"].subs({Ks: K, ss: 1 / (r * K)}) / K)
    roots = [x for x in sp.solve(sp.Eq(pred, 0), r) if x.is_positive]
    flow = od.v2_metzler_threshold(3)
    ev["v2_threshold_f_over_K_phi"] = {
        "derived_from_taps": [str(x) for x in roots], "gap_flow_metzler_n3": flow,
        "kernel_min_below_above": [od.kernel_min(od.gap_matrix_numeric(3, 1.0, x * flow),
                                                 4.0, 401)[0] for x in (0.95, 1.05)]}
    if len(roots) != 1 or not np.isfinite(flow) or abs(float(roots[0]) - flow) > 1e-9:
        return None
    below, above = ev["v2_threshold_f_over_K_phi"]["kernel_min_below_above"]
    if below < -1e-12 or above >= -1e-12:
        return None
    return roots[0]


def _order_v3(a: Mapping[str, Any] | None = None, thresholds: bool = True) -> Result:
    a = _V3 if a is None else a
    ev: dict[str, Any] = {
        "gap_flow": "w' = K_Omega (C - I) d, d' = w + (P - I) xi + K_phi (C - I) d (2nd order)",
        "nonconstant_xi": "n >= 4, xi_i > xi_{i+1} for some i: d_i = d_{i+-1} = eps: "
                          "d_i'(0) <= xi_{i+1} - xi_i + 2 K_phi eps < 0"}
    if a["K_Omega"] == "zero" and a["xi"] == "equal":
        # Omega^r stays 0 and (P - I) xi = 0: the Version 1 gap flow, Metzler for K_phi >= 0
        taps = _taps(1)
        ev["reduces_to"] = {k: str(v) for k, v in taps.items()}
        ok = _nonnegative(taps["succ"], "positive", None) and \
            _nonnegative(taps["pred"], "positive", None)
        return Result("proved" if ok else "open", ("sympy", "metzler"), ev)
    if thresholds:
        ev["xi_equal_threshold_K_Omega_over_K_phi^2"] = _v3_thresholds()
    case = od.v3_counterexample_equal_xi() if a["xi"] == "equal" else \
        od.v3_forcing_counterexample()
    ev["initial_order"] = _initial_order(case)
    if not ev["initial_order"]["ok"]:
        return Result("open", ("expm",), ev)
    rec = _crossing(case, 20.0)
    ev["single_forcing_counterexample"] = _crossing(od.v3_forcing_counterexample(), 20.0)
    if rec["t_cross"] is not None:
        return Result("refuted", ("expm", "bisection"), ev, counterexample=rec)
    return Result("open", ("expm",), ev)


def _collision_free(a: Mapping[str, Any]) -> Result:
    rho0, R, kr = sp.symbols("rho_i0 R K_rho", positive=True)
    rj = sp.Symbol("rho_j0", positive=True)
    t = sp.Symbol("t", real=True)
    diff = sp.simplify((R + (rho0 - R) * sp.exp(-kr * t)) - (R + (rj - R) * sp.exp(-kr * t)))
    per = {}
    for v in a["versions"]:
        if v in (1, 2):
            per[v] = _order({"version": v, "K_phi": "positive",
                             "condition": a["v2_condition"] if v == 2 else None})
        else:
            per[v] = _order_v3({"K_Omega": "positive", "xi": "equal"}, thresholds=False)
    ev = {"radius_difference": str(diff),
          "argument": "two references meet iff rho_i = rho_j and phi_i = phi_j (mod 2 pi); the "
                      "radii differ for all t iff rho_i0 != rho_j0; with equal radii they meet "
                      "iff their phases cross",
          "ordering_verdicts": {str(v): r.verdict for v, r in per.items()}}
    if all(r.verdict == "proved" for r in per.values()):
        return Result("proved", ("sympy", "metzler"), ev)
    bad = next(r for r in per.values() if r.verdict != "proved")
    if bad.counterexample is None:
        return Result("open", ("sympy",), ev)
    cx = {**bad.counterexample, "rho0": [0.8] * bad.counterexample["n"], "R": 0.5}
    return Result("conditional", ("sympy", "expm"), ev, counterexample=cx,
                  condition="distinct initial positions and: Version 1 (any gains); Version 2 "
                            "with K_phi >= 1/s or n <= 2; Version 3 only when its phases do "
                            "not cross (order-v3), or all initial radii distinct")


def _nhat(a: Mapping[str, Any]) -> Result:
    from proofs.claims.propositions import _splay_gap

    n = sp.Symbol("n", integer=True, positive=True)
    d, steps = _splay_gap()
    nhat = sp.simplify(2 * sp.pi / d)
    asserted = sp.sympify(a["limit"], locals={"n": n})
    ok = sp.simplify(nhat - asserted.subs(n, sp.Symbol("n", integer=True, positive=True))) == 0
    ev = {"limit": "Delta -> d 1 with d = 2 pi/n at e = 0 (prop2), so n_hat = 2 pi/Delta -> "
                   "2 pi/d", "splay_gap": steps, "n_hat_limit": str(nhat),
          "note": "while the order holds, Delta_i = (d_i + d_{i-1})/2 > 0 and n_hat is finite"}
    if ok:
        return Result("proved", ("sympy", "group-ring"), ev)
    from proofs.reference import ring, trajectory

    c = Case(2, (0.0, 0.7, 2.9), K_phi=1.0, s=2.0)
    _, z = trajectory(c, 200.0, 2)
    _, D, _, g = ring(3)
    delta = D @ z[-1, :3] + g
    return Result("refuted", ("sympy", "expm"), ev,
                  counterexample={"case": c.as_dict(), "T": 200.0,
                                  "n_hat": (2 * np.pi / delta).tolist(),
                                  "asserted": float(asserted.subs(n, 3))})


def _order_v2() -> Result:
    """The order-v2 check on its asserted statement (used by the encircle_core tests)."""
    return _order(_V2)


_V2 = {"version": 2, "K_phi": "positive", "condition": None}
_V3 = {"K_Omega": "positive", "xi": "equal"}
_G2 = "K_phi > 0, s > 0"
CLAIMS = (
    Claim("order-v1", "Appendix, closing remark", "along the whole trajectories of (3) the "
          "reference phases keep their initial order", _order,
          {"version": 1, "K_phi": "positive", "condition": None},
          (mutant("the same statement for Eq. (4)", version=2),
           mutant("gain domain: any real K_phi", K_phi="real")),
          {"n": "all n >= 2 (circulant taps, symbolic)", "gains": "K_phi > 0, any Omega"}),
    Claim("order-v2", "Appendix, closing remark", "along the whole trajectories of (4) the "
          "reference phases keep their initial order", _order, _V2,
          (mutant("condition K_phi s >= 1 added", condition="K_phi*s >= 1"),
           mutant("the same statement for Eq. (3)", version=1)),
          {"n": "all n >= 2 (circulant taps, symbolic)", "gains": _G2}),
    Claim("order-v3", "Appendix, closing remark (conjecture)", "along the whole trajectories of "
          "(5-6) the reference phases keep their initial order", _order_v3, _V3,
          (mutant("K_Omega = 0 (no frequency agreement)", K_Omega="zero"),),
          {"n": "n = 4 (threshold and counterexample)", "gains": "K_phi, K_Omega > 0"}),
    Claim("reference-collision-free", "Sec. 7, future work", "the reference trajectories never "
          "meet", _collision_free, {"versions": (1, 2, 3), "v2_condition": None},
          (mutant("Version 1 only", versions=(1,)),
           mutant("Versions 1-2 with K_phi s >= 1", versions=(1, 2),
                  v2_condition="K_phi*s >= 1")),
          {"n": "all n >= 2 (via the ordering claims)", "gains": "per version"},
          ("order-v1", "order-v2", "order-v3", "eq2-radius")),
    Claim("prop2-nhat", "Sec. 4, Version 2", "the estimate n_hat_i = 2 pi / Delta_i^r converges "
          "to n", _nhat, {"limit": "n"},
          (mutant("limit n - 1", limit="n - 1"), mutant("limit 2 pi/n", limit="2*pi/n")),
          {"n": "all n >= 1 (symbolic)", "gains": _G2}, ("prop2",)),
)
