"""Phase ordering along whole trajectories (closing remark of the Appendix) and Sec. 7."""

from __future__ import annotations

import numpy as np
import sympy as sp

from proofs import ordering as od
from proofs.reference import Case, first_crossing, ring, trajectory
from proofs.registry import Claim, Result


def _taps() -> dict[str, str]:
    return {k: str(v) for k, v in od.gap_matrix_taps().items()}


def _order_v1() -> Result:
    taps = od.gap_matrix_taps()
    metzler = sp.simplify(taps["succ"].subs(od.f, 0)) == od.K / 2 and \
        sp.simplify(taps["pred"].subs(od.f, 0)) == od.K / 2 and taps["row_sum"] == 0
    kern = {n: od.kernel_min(od.gap_matrix_numeric(n, 1.0, 0.0), 30.0, 301)[0]
            for n in range(2, 17)}
    rng = np.random.default_rng(11)
    flow_err = od.gap_flow_matches(Case(1, (0.1, 1.0, 2.5, 4.0, 6.0), K_phi=0.8, Omega=0.3), 2.0)
    search = od.search_crossing(lambda x: Case(1, od.phases_from_free(x), K_phi=1.0, Omega=0.5),
                                5, rng, t_end=10.0, starts=2, maxfev=200)
    ok = metzler and min(kern.values()) >= -1e-12 and flow_err < 1e-9 and search["ratio"] > 1 - 1e-6
    ev = {"gap_flow": "d' = K_phi (C - I) d (constants cancel, all n)",
          "taps_V2(f=0 for V1)": _taps(),
          "argument": "K_phi(C - I) is Metzler with zero row sums => exp(G t) row-stochastic, >= 0 "
                      "=> min_i d_i(t) >= min_i d_i(0) > 0 for every t, n, K_phi, Omega",
          "kernel_min_n_2_16": min(kern.values()), "gap_flow_vs_phase_flow_error": flow_err,
          "nelder_mead_min_gap_ratio": search["ratio"]}
    return Result("proved" if ok else "open", ("sympy", "expm", "nelder-mead"), ev)


def _order_v2() -> Result:
    taps = od.gap_matrix_taps()
    pred_sign = sp.factor(taps["pred"])
    thresholds = {n: od.v2_ratio_threshold(n) for n in (2, 3, 4, 7)}
    cx_case = od.v2_counterexample(n=3, kphi=0.5, s=0.5)
    rec = od.crossing_record(cx_case, 10.0)
    keep = first_crossing(Case(2, cx_case.phi0, K_phi=2.0, s=0.5), 40.0)
    ev = {"taps": _taps(), "pred_weight": str(pred_sign),
          "argument": "Metzler iff (K_phi - f)/2 >= 0 (n >= 3; for n = 2 the taps add to K_phi): "
                      "then the min principle of order-v1; if f > K_phi the field at the boundary "
                      "point d = 2 pi e_{i-1} is d_i' = (K_phi - f) pi < 0",
          "numeric_threshold_f_over_K": {str(k): (v if np.isfinite(v) else "none")
                                       for k, v in thresholds.items()},
          "same_phases_K_phi=2_no_crossing": keep is None}
    if rec["t_cross"] is not None and keep is None and thresholds[2] == float("inf"):
        return Result("conditional", ("sympy", "expm", "bisection"), ev,
                      condition="K_phi >= 1/s (i.e. K_phi s >= 1), or n <= 2", counterexample=rec)
    return Result("proved" if rec["t_cross"] is None else "open", ("sympy", "expm"), ev)


def _order_v3() -> Result:
    ratios = {n: od.v3_ratio_threshold(n) for n in (2, 3, 4, 6)}
    eq = od.crossing_record(od.v3_counterexample_equal_xi(), 20.0)
    forced = od.crossing_record(od.v3_forcing_counterexample(), 20.0)
    ev = {"gap_flow": "w' = K_Omega (C - I) d, d' = w + (P - I) xi + K_phi (C - I) d (2nd order)",
          "xi_equal_threshold_K_Omega_over_K_phi^2": {str(k): (v if np.isfinite(v) else "none")
                                                    for k, v in ratios.items()},
          "xi_equal_note": "with xi = const, Omega^r(0) = 0 the order is kept for every initial "
                           "order iff K_Omega/K_phi^2 <= r*(n) (numeric, bisection on the kernel)",
          "nonconstant_xi": "n >= 4, xi_i > xi_{i+1} for some i (always, unless xi is constant): "
                            "d_i = d_{i+-1} = eps: d_i'(0) <= xi_{i+1} - xi_i + 2 K_phi eps < 0",
          "single_forcing_counterexample": forced}
    if eq["t_cross"] is not None:
        return Result("refuted", ("expm", "bisection"), ev, counterexample=eq)
    return Result("open", ("expm",), ev)


def _collision_free() -> Result:
    rho0, R, kr = sp.symbols("rho_i0 R K_rho", positive=True)
    rj = sp.Symbol("rho_j0", positive=True)
    t = sp.Symbol("t", real=True)
    diff = sp.simplify((R + (rho0 - R) * sp.exp(-kr * t)) - (R + (rj - R) * sp.exp(-kr * t)))
    cx = od.crossing_record(od.v2_counterexample(n=3, kphi=0.5, s=0.5), 10.0)
    cx["rho0"] = [0.8, 0.8, 0.8]
    cx["R"] = 0.5
    ev = {"radius_difference": str(diff),
          "argument": "two references meet iff rho_i = rho_j and phi_i = phi_j (mod 2 pi); the "
                      "radii differ for all t iff rho_i0 != rho_j0; with equal radii they meet "
                      "iff their phases cross (order-v1/v2/v3)",
          "version1": "never (min gap non-decreasing): chord >= 2 min(rho^r) sin(min_gap0/2)",
          "version2": "never iff K_phi >= 1/s or n <= 2", "version3": "not in general (order-v3)"}
    if cx["t_cross"] is not None:
        return Result("conditional", ("sympy", "expm"), ev, counterexample=cx,
                      condition="distinct initial positions and: Version 1 (any gains); Version 2 "
                                "with K_phi >= 1/s or n <= 2; Version 3 only when its phases do "
                                "not cross (order-v3), or all initial radii distinct")
    return Result("open", ("sympy",), ev)


def _nhat() -> Result:
    rng = np.random.default_rng(5)
    errs = []
    for n in (1, 2, 3, 5, 8):
        c = Case(2, tuple(np.sort(rng.uniform(0, 2 * np.pi, n))), K_phi=float(rng.uniform(0.5, 2)),
                 s=float(rng.uniform(0.5, 3)))
        _, z = trajectory(c, 300.0, 3)
        _, D, _, g = ring(n)
        delta = D @ z[-1, :n] + g
        errs.append(float(np.max(np.abs(2 * np.pi / delta - n))))
    cx = od.v2_counterexample(n=3, kphi=0.5, s=0.5)
    _, z = trajectory(cx, 1.0, 1001)
    _, D, _, g = ring(3)
    dmin = float((z[:, :3] @ D.T + g).min())
    ok = max(errs) < 1e-6
    ev = {"limit": "Delta -> 2 pi/n (from e_phi -> 0, see prop2), so n_hat_i -> n",
          "max_|n_hat-n|_at_T": max(errs),
          "transient_min_Delta_fixed_index_after_crossing": dmin,
          "note": "while the order holds, Delta_i = (d_i + d_{i-1})/2 > 0 and n_hat is finite"}
    return Result("proved" if ok else "open", ("closed-form", "expm"), ev)


CLAIMS = (
    Claim("order-v1", "Appendix, closing remark", "along the whole trajectories of (3) the "
          "reference phases keep their initial order", _order_v1),
    Claim("order-v2", "Appendix, closing remark", "along the whole trajectories of (4) the "
          "reference phases keep their initial order", _order_v2),
    Claim("order-v3", "Appendix, closing remark (conjecture)", "along the whole trajectories of "
          "(5-6) the reference phases keep their initial order", _order_v3),
    Claim("reference-collision-free", "Sec. 7, future work", "the reference trajectories never "
          "meet", _collision_free),
    Claim("prop2-nhat", "Sec. 4, Version 2", "the estimate n_hat_i = 2 pi / Delta_i^r converges to "
          "n", _nhat),
)
