"""The Lemma and Propositions 1-3 rebuilt as machine-checked steps (Appendix)."""

from __future__ import annotations

import numpy as np
import sympy as sp

from proofs import circulant as circ
from proofs import lemma as lem
from proofs.reference import Case, ring, sorted_flow, trajectory
from proofs.registry import Claim, Result

K, KO, f = circ.Kphi, circ.KOm, circ.f_sym
SMALL = range(1, 7)


def _phi(n: int) -> sp.Matrix:
    return sp.Matrix(sp.symbols(f"phi1:{n + 1}", real=True))


def _lemma() -> Result:
    sym = lem.lemma_symbolic()
    rng = np.random.default_rng(7)
    cp = []
    for n in range(1, 5):
        Bm = sp.Matrix(n, n, lambda i, j: int(rng.integers(-3, 4)))
        cp.append(lem.charpoly_identity(Bm, sp.Rational(3, 2), sp.Rational(-2, 5)))
    num = max(lem.lemma_numeric(rng, n) for n in range(1, 17))
    ok = sym["residual_mod_quadratic"] == "[0, 0]" and all(cp) and num < 1e-9
    ev = {**sym, "charpoly_identity_exact_n_1_4": cp, "numeric_max_residual_n_1_16": num,
          "stronger": "det(lambda I - A) = det(lambda^2 I - (k1 + k2 lambda) B): the Lemma's "
                      "eigenvalues are all of A's, with multiplicity"}
    return Result("proved" if ok else "open", ("sympy", "numeric"), ev)


def _decay_check(cases: list[Case], t_end: float, rate_of) -> float:
    """Worst ``(|e(t)| - |e(0)| exp(-rate t)) / |e(0)|`` over the exact flows (<= 0 + rounding)."""
    worst = 0.0
    for c in cases:
        ts, z = trajectory(c, t_end, 201)
        n = c.n
        C, _, b, _ = ring(n)
        e = z[:, :n] @ (C - np.eye(n)).T + b
        if c.version == 3:
            continue
        nrm = np.linalg.norm(e, axis=1)
        if nrm[0] == 0:
            continue
        worst = max(worst, float(np.max(nrm / nrm[0] - np.exp(-rate_of(c) * ts))))
    return worst


def _random_cases(version: int, rng: np.random.Generator, ns=(1, 2, 3, 5, 8, 16)) -> list[Case]:
    out = []
    for n in ns:
        phi0 = np.sort(rng.uniform(0, 2 * np.pi, n))
        out.append(Case(version, tuple(phi0), K_phi=float(rng.uniform(0.2, 2)),
                        Omega=float(rng.uniform(-1, 1)), s=float(rng.uniform(0.5, 5)),
                        K_Omega=float(rng.uniform(0.1, 2)),
                        xi=tuple(rng.uniform(-1, 1, n))))
    return out


def _prop12(version: int) -> Result:
    Om = sp.Symbol("Omega", real=True)
    steps = {}
    for n in SMALL:
        L, Dn, phi = circ.C(n) - sp.eye(n), circ.D(n), _phi(n)
        e = L * phi + circ.b(n)
        rate = Om * sp.ones(n, 1) + K * e if version == 1 else f * (Dn * phi + circ.g(n)) + K * e
        M = K * L if version == 1 else K * L + f * Dn
        steps[n] = {"error_dynamics": sp.simplify(L * rate - M * e) == sp.zeros(n, 1),
                    "invariance_1'e(0)=0": sp.simplify((sp.ones(1, n) * e)[0]) == 0,
                    "1'M=0": sp.ones(1, n) * M == sp.zeros(1, n)}
        if version == 2:
            star = sp.Matrix([2 * sp.pi * k / n for k in range(n)])
            steps[n]["Delta(splay)=2pi/n"] = sp.simplify(Dn * star + circ.g(n)
                                                         - 2 * sp.pi / n * sp.ones(n, 1)) \
                == sp.zeros(n, 1)
    eig = circ.eig_prop1() if version == 1 else circ.eig_prop2()
    re = sp.simplify(sp.re(sp.expand_complex(eig)))
    rng = np.random.default_rng(100 + version)
    cases = _random_cases(version, rng)

    def rate_of(c: Case) -> float:
        return c.K_phi * (1 - np.cos(2 * np.pi / c.n)) if c.n > 1 else 1.0

    bound = _decay_check(cases, 10.0, rate_of)
    limits = []
    for c in cases:
        ts, z = trajectory(c, 60.0 / c.K_phi * max(1, c.n**2 / 10), 3)
        phiT = z[-1, :c.n]
        C, Dm, b, g = ring(c.n)
        rateT = (c.Omega + c.K_phi * ((C - np.eye(c.n)) @ phiT + b)) if version == 1 else \
            (Dm @ phiT + g) / c.s + c.K_phi * ((C - np.eye(c.n)) @ phiT + b)
        target = c.Omega if version == 1 else 2 * np.pi / (c.n * c.s)
        limits.append(float(np.max(np.abs(rateT - target))))
    ok = all(all(s.values()) for s in steps.values()) and bound <= 1e-9 and max(limits) < 1e-6
    ev = {"steps_exact_n_1_6": {str(n): s for n, s in steps.items()},
          "general_n": "error dynamics e' = M e from (C-I)1 = 0 (and (C-I)g - Db = 0, commuting "
                       "circulants, see appendix-identities) for all n; 1'M = 0 and 1'e(0) = 0",
          "spectrum": str(eig), "real_part": str(re),
          "rate": "K_phi (1 - cos(2 pi/n)) on 1^perp (n >= 2)",
          "decay_bound_worst_excess": bound, "limit_rate_error_max": max(limits)}
    if version == 2:
        ev["typo"] = "the proof's 'hat phi_i^r converges to 2 pi/n' means Delta_i^r"
        ev["scope"] = ("fixed indexing (Appendix). The sorted planner equals it iff no crossing: "
                       "K_phi >= 1/s or n <= 2 (order-v2); outside, sorted runs below converged")
        from proofs.ordering import v2_counterexample
        runs = []
        for n in (3, 4, 6):
            r = sorted_flow(v2_counterexample(n=n), 40.0, 1e-2)
            runs.append({"n": n, "final_max_gap_error": r["final_max_gap_error"],
                         "smallest_gap": r["smallest_gap"]})
        ev["sorted_planner_after_crossing"] = runs
        ok = ok and all(r["final_max_gap_error"] < 1e-3 for r in runs)
    return Result("proved" if ok else "open", ("sympy-exact", "closed-form", "expm"), ev)


def _prop3() -> Result:
    steps = {}
    for n in range(1, 5):
        r = lem.v3_error_rates(n)
        steps[n] = sp.simplify(r["derived"] - r["A_on_(eOm,ephi)"]) == sp.zeros(2 * n, 1)
    mu_ = sp.Symbol("s", positive=True)  # mu = -s < 0
    quad = sp.Poly(lem.lam**2 + K * mu_ * lem.lam + KO * mu_, lem.lam)
    hurwitz = (quad.all_coeffs()[1] > 0) and (quad.all_coeffs()[2] > 0)
    # zero eigenvalue: Jordan block (geometric multiplicity 1, algebraic 2)
    At = sp.Matrix(lem.block(circ.C(4) - sp.eye(4), sp.Rational(1, 3), sp.Rational(3, 2)))
    alg = sp.roots(At.charpoly(lem.lam).as_expr(), lem.lam).get(0, 0)
    geo = 8 - At.rank()
    rng = np.random.default_rng(303)
    cases = _random_cases(3, rng, ns=(1, 2, 3, 5, 8))
    lim = []
    for c in cases:
        _, z = trajectory(c, 400.0, 3)
        n = c.n
        phiT, OmT = z[-1, :n], z[-1, n:2 * n]
        C, _, b, _ = ring(n)
        rate = OmT + c.K_phi * ((C - np.eye(n)) @ phiT + b) + np.asarray(c.xi)
        lim.append({"n": n, "rate_minus_mean_xi": float(np.max(np.abs(rate - np.mean(c.xi)))),
                    "mean_Omega_r": float(np.mean(OmT))})
    ok = (all(steps.values()) and bool(hurwitz) and alg == 2 and geo == 1
          and all(r["rate_minus_mean_xi"] < 1e-6 and abs(r["mean_Omega_r"]) < 1e-9 for r in lim))
    ev = {"error_dynamics_exact_n_1_4": steps,
          "spectrum": "lambda^2 - K_phi mu lambda - K_Omega mu = 0, mu = cos(2 pi m/n) - 1 (Lemma)",
          "hurwitz": "mu < 0: coefficients K_phi |mu| > 0, K_Omega |mu| > 0 => Re lambda < 0",
          "zero_eigenvalue": {"algebraic": int(alg), "geometric": int(geo),
                              "generalized_eigenspace": "span{(1,0),(0,1)} (Jordan block)"},
          "invariance": "1'e_phi' = 0, 1'e_Omega' = K_Omega 1'e_phi, 1'e_Omega(0) = 1'(xi - "
                        "mean(xi) 1) = 0 since Omega^r(0) = 0",
          "omega_average": "1'Omega^r' = K_Omega 1'e_phi = 0: mean(Omega^r) = 0 for all t, so "
                           "Omega_i^r -> mean(xi) - xi_i and phi_i^r' -> mean(xi)",
          "limits": lim}
    return Result("proved" if ok else "open", ("sympy-exact", "lemma", "expm"), ev)


def _block_order() -> Result:
    r = lem.v3_error_rates(2)
    stated_ok = sp.simplify(r["derived_in_stated_order"] - r["A_on_(ephi,eOm)"]) == sp.zeros(4, 1)
    printed_ok = sp.simplify(r["derived"] - r["A_on_(eOm,ephi)"]) == sp.zeros(4, 1)
    ev = {"matrix_correct_for_order": "(e_Omega, e_phi)" if printed_ok else "neither",
          "stated_order_e=(e_phi,e_Omega)_consistent": bool(stated_ok),
          "matrix_in_stated_order": "[[K_phi (C-I), C-I], [K_Omega I, 0]]",
          "other_typos": "'(C - I)(Omega^r + u)' must read (C - I)(Omega^r + xi); "
                         "'Omega_d(0) = 0' in (A.3) must read Omega^r(0) = 0"}
    if printed_ok and not stated_ok:
        vals = {s: v for s, v in zip(sorted(r["derived"].free_symbols, key=str),
                                     [1, 1, 0.5, 0.3, 2.0, 0.0, 1.0, -1.0], strict=False)}
        cx = {"n": 2, "point": {str(k): v for k, v in vals.items()},
              "derived_(e_phi', e_Omega')": [float(x) for x in
                                             r["derived_in_stated_order"].subs(vals).evalf()],
              "A_times_(e_phi, e_Omega)": [float(x) for x in r["A_on_(ephi,eOm)"].subs(vals)
                                           .evalf()]}
        return Result("refuted", ("sympy-exact",), ev, counterexample=cx)
    return Result("proved" if stated_ok else "open", ("sympy-exact",), ev)


def _eigen_relation() -> Result:
    mu_ = sp.Symbol("s", positive=True)  # mu = -s
    l1, l2 = sp.solve(lem.lam**2 + K * mu_ * lem.lam + KO * mu_, lem.lam)
    disc = sp.factor(K**2 * mu_**2 - 4 * KO * mu_)
    re_complex = sp.simplify((l1 + l2) / 2)  # real part when the roots are complex
    n, kphi, kom = 4, 1.0, 0.1
    C, _, _, _ = ring(n)
    L = C - np.eye(n)
    At = np.block([[np.zeros((n, n)), kom * np.eye(n)], [L, kphi * L]])
    eigs = np.linalg.eigvals(At)
    mus = np.linalg.eigvalsh(L)
    ev = {"roots": [str(l1), str(l2)], "discriminant/(mu=-s)": str(disc),
          "real_part_if_complex": str(re_complex),
          "exact_statement": "Re lambda = K_phi mu / 2 for both roots iff K_phi^2 |mu| <= "
                             "4 K_Omega; otherwise two real roots (K_phi mu +- sqrt(disc))/2",
          "signs": "Re lambda < 0 for every mu < 0 and all gains (Hurwitz): that part holds"}
    if disc != 0:
        cx = {"n": n, "K_phi": kphi, "K_Omega": kom,
              "eig_C-I": sorted(float(m) for m in mus),
              "real_parts_A_tilde": sorted(float(e.real) for e in eigs),
              "half_of_K_phi_mu": sorted(float(kphi * m / 2) for m in mus)}
        return Result("conditional", ("sympy", "numeric"), ev, counterexample=cx,
                      condition="K_phi^2 (1 - cos(2 pi floor(n/2)/n)) <= 4 K_Omega (all modes "
                                "complex); the factor is then K_phi/2 (1/2 only if K_phi = 1)")
    return Result("proved", ("sympy",), ev)


def _smallest() -> Result:
    vals = {n: circ.min_eig_C_minus_I(n) for n in range(1, 17)}
    exact = {n: sp.nsimplify(min(sp.cos(2 * sp.pi * m / n) - 1 for m in range(n)))
             for n in range(1, 9)}
    is_m2 = [n for n, v in vals.items() if abs(v + 2) < 1e-12]
    ev = {"closed_form": "min_m cos(2 pi m/n) - 1 = cos(2 pi floor(n/2)/n) - 1; = -2 iff some "
                         "2 pi m/n = pi, i.e. n even; odd n: -1 - cos(pi/n) > -2",
          "values": {str(n): v for n, v in vals.items()},
          "exact_n_1_8": {str(n): str(v) for n, v in exact.items()},
          "always_true": "spectrum of C - I lies in [-2, 0] for every n"}
    if is_m2 == [n for n in vals if n % 2 == 0] and 3 not in is_m2:
        return Result("conditional", ("closed-form", "sympy"), ev, condition="n even",
                      counterexample={"n": 3, "eigenvalues_C-I": [0.0, -1.5, -1.5]})
    return Result("proved", ("closed-form",), ev)


CLAIMS = (
    Claim("lemma", "Appendix, Lemma", "roots of lambda^2 - k2 mu lambda - k1 mu are eigenvalues of "
          "[[0, k1 I], [B, k2 B]] with eigenvectors (k1 u, lambda u)", _lemma),
    Claim("prop1", "Sec. 4, Prop. 1", "(2),(3): rho^r -> R, phi^r -> bar phi^r, phi^r' -> Omega "
          "exponentially for any R, Omega, initial phases", lambda: _prop12(1)),
    Claim("prop2", "Sec. 4, Prop. 2", "(2),(4): rho^r -> R, phi^r -> bar phi^r, phi^r' -> 2pi/(ns) "
          "exponentially for any R, s, initial phases", lambda: _prop12(2)),
    Claim("prop3", "Sec. 4, Prop. 3", "(2),(5-6): rho^r -> R, phi^r -> bar phi^r, "
          "phi^r' -> mean xi exponentially for any R and initial phases", _prop3),
    Claim("prop3-block-order", "Appendix, proof of Prop. 3", "e = (e_phi, e_Omega) obeys "
          "e' = [[0, K_Omega I], [C-I, K_phi(C-I)]] e", _block_order),
    Claim("prop3-eigen-relation", "Appendix, proof of Prop. 3", "real parts of the eigenvalues of "
          "A_tilde are those of C - I up to a 1/2 factor", _eigen_relation),
    Claim("prop3-smallest-eigenvalue", "Appendix, proof of Prop. 3",
          "the smallest eigenvalue of C - I is -2", _smallest),
)
