"""The Lemma and Propositions 1-3 rebuilt as machine-checked steps (Appendix), for every n.

Every step is a computation in the ring of circulants ``R_n = Q[P]/(P^n - 1)`` with n a
symbol (:mod:`proofs.groupring`): the error dynamics are Laurent identities, the spectrum
is ``c(w^m)`` with the mode index m and n symbols, the sign of the real parts is decided
under the asserted gain domain, and the limits are derived from the gap vector. No team
size is enumerated; the counterexamples of mutated statements are exact flows at one n.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs import groupring as gr
from proofs.reference import Case, ring, trajectory
from proofs.registry import Claim, Result, mutant

n_ = gr.n_pos
m_ = sp.Symbol("m", integer=True)
S_ = sp.Symbol("S", positive=True)  # sin(pi m/n)^2 > 0 for m != 0 mod n
s_ = sp.Symbol("s", positive=True)
Om_ = sp.Symbol("Omega", real=True)
xibar = sp.Symbol("xi_bar", real=True)
lam = sp.Symbol("lambda")
ALL_N = "all n >= 1 (symbolic n, mode index m)"


def _same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.simplify(sp.expand_trig(a - b)) == 0


def _slowest_rate(K: sp.Expr) -> dict[str, str]:
    """``min_{m=1..n-1} 2 K sin^2(pi m/n) = 2 K sin^2(pi/n)``: ``sin(pi x)`` is concave on
    ``[0, 1]`` (second derivative below) and symmetric about 1/2, so its minimum over
    ``[1/n, 1 - 1/n]`` is at the ends."""
    x = sp.Symbol("x", positive=True)
    return {"d2/dx2 sin(pi x)": str(sp.diff(sp.sin(sp.pi * x), x, 2)),
            "sin(pi (1 - 1/n)) - sin(pi/n)": str(sp.simplify(
                sp.sin(sp.pi * (1 - 1 / n_)) - sp.sin(sp.pi / n_))),
            "rate": str(sp.simplify(K * (1 - sp.cos(2 * sp.pi / n_))))}


@lru_cache(maxsize=1)
def _splay_gap() -> tuple[sp.Expr, dict[str, str]]:
    """Gap ``d`` of the error-free state: ``e = (P - 1)/(2P) d_vec`` so ``e = 0`` iff the
    gap vector is in ``ker(P - 1) = span{1}``; ``1' d_vec = 2 pi`` gives ``d = 2 pi/n``."""
    e = (gr.C - 1) * gr.Phi + gr.B_VEC
    gap = gr.gaps(gr.Phi)
    _, delta = gr.neighbour_vectors(gr.Phi)
    d = sp.Symbol("d")
    dval = sp.solve(sp.Eq(n_ * d, gr.ones_dot(gap)), d)[0]
    steps = {"e - (P-1)/(2P) gaps": str(sp.simplify(e - (gr.P - 1) / (2 * gr.P) * gap)),
             "Delta - (P+1)/(2P) gaps": str(sp.simplify(delta - (gr.P + 1) / (2 * gr.P) * gap)),
             "e at gaps = d 1": str(gr.reduce((gr.P - 1) / (2 * gr.P) * d * gr.ONE)),
             "Delta at gaps = d 1": str(gr.reduce((gr.P + 1) / (2 * gr.P) * d * gr.ONE)),
             "1' gaps": str(gr.ones_dot(gap)), "d": str(dval)}
    return dval, steps


def _case(version: int, **kw: Any) -> Case:
    base = dict(phi0=(0.0, 0.7, 2.9), K_phi=1.0, Omega=0.3, s=2.0, K_Omega=0.5,
                xi=(0.2, -0.1, 0.5))
    base.update(kw)
    return Case(version, **base)


def _measured(c: Case, t_end: float) -> dict[str, Any]:
    """Exact flow of one case: final phase rates, ``|e(T)|/|e(0)|`` and the decay rate."""
    ts, z = trajectory(c, t_end, 2)
    n = c.n
    C, Dm, b, g = ring(n)
    L = C - np.eye(n)
    e0, eT = L @ z[0, :n] + b, L @ z[-1, :n] + b
    if c.version == 1:
        rate = c.Omega + c.K_phi * eT
    elif c.version == 2:
        rate = (Dm @ z[-1, :n] + g) / c.s + c.K_phi * eT
    else:
        rate = z[-1, n:2 * n] + c.K_phi * eT + np.asarray(c.xi)
    ratio = float(np.linalg.norm(eT) / np.linalg.norm(e0))
    return {"case": c.as_dict(), "T": t_end, "final_rates": [float(r) for r in rate],
            "error_ratio": ratio, "measured_rate": -float(np.log(ratio)) / t_end}


def _num(expr: str, **vals: float) -> float:
    syms = {"n": n_, "s": s_, "Omega": Om_, "K_phi": sp.Symbol("K_phi"),
            "xi_bar": xibar, "K_Omega": sp.Symbol("K_Omega"), "xi_sum": n_ * xibar}
    e = sp.sympify(expr, locals=syms)
    return float(e.subs({syms[k]: v for k, v in vals.items()}))


# --------------------------------------------------------------------------- the Lemma
def _lemma(a: Mapping[str, Any]) -> Result:
    k1, k2, mu = sp.symbols("k1 k2 mu", nonzero=True)
    loc = {"k1": k1, "k2": k2, "mu": mu, "lam": lam}
    quad = sp.sympify(a["quadratic"], locals=loc)
    v1, v2 = (sp.sympify(x, locals=loc) for x in a["eigvec"])
    # block reduction for every n: A (x u, y u) = (k1 y u, (x + k2 y) B u) with B u = mu u
    x, y, u = sp.symbols("x y u")
    top, bottom = k1 * y * u, mu * (x * u + k2 * y * u)  # B u -> mu u
    M2 = sp.Matrix([[sp.diff(top, x) / u, sp.diff(top, y) / u],
                    [sp.diff(bottom, x) / u, sp.diff(bottom, y) / u]]).applyfunc(sp.simplify)
    vec = sp.Matrix([v1, v2])
    res = [sp.rem(sp.expand(r), sp.Poly(quad, lam).as_expr(), lam) for r in M2 * vec - lam * vec]
    # all eigenvalues: det of a block matrix with commuting blocks is det(PS - QR)
    beta = sp.Symbol("B")  # B as an element of the commutative algebra it generates
    blockdet = sp.expand(sp.Matrix([[lam, -k1], [-beta, lam - k2 * beta]]).det())
    ev = {"reduced_2x2": str(M2.tolist()), "residual_mod_quadratic": str(res),
          "char_poly_2x2": str(sp.factor((lam * sp.eye(2) - M2).det())),
          "det(lambda I - A)": f"det({blockdet}) with B -> the n x n matrix (commuting "
                               "blocks): the roots are all of A's eigenvalues",
          "eigvec_nonzero": "first component k1 u != 0 (k1 != 0)"}
    nonzero = sp.simplify(v1) != 0 or sp.simplify(v2) != 0
    if all(sp.simplify(r) == 0 for r in res) and nonzero:
        return Result("proved", ("sympy", "block-reduction"), ev)
    vals = {k1: 1.5, k2: -0.4, mu: 2.0}
    roots = [complex(r) for r in sp.Poly(quad.subs(vals), lam).nroots()]
    A = np.array([[0.0, 1.5], [2.0, -0.8]])  # n = 1, B = [[mu]]
    cx = {"n": 1, "B": [[2.0]], "k1": 1.5, "k2": -0.4, "asserted_roots": [str(r) for r in roots],
          "eigenvalues_of_A": [str(complex(z)) for z in np.linalg.eigvals(A)],
          "residual": [str(sp.simplify(r).subs(vals)) for r in res]}
    return Result("refuted", ("sympy",), ev, counterexample=cx)


# ------------------------------------------------------------------------- Props 1 and 2
@lru_cache(maxsize=8)
def _prop12_derivation(version: int, k_domain: str) -> dict[str, Any]:
    """The general-n steps of Props. 1-2 under a gain domain (cached: mutants reuse it)."""
    K = gr.gain_symbol("K_phi", k_domain)
    f = 1 / s_
    e = (gr.C - 1) * gr.Phi + gr.B_VEC
    _, delta = gr.neighbour_vectors(gr.Phi)
    if version == 1:
        rate = Om_ * gr.ONE + K * e
        M = K * (gr.C - 1)
    else:
        rate = f * (gr.D * gr.Phi + gr.G_VEC) + K * e
        M = K * (gr.C - 1) + f * gr.D
    steps = {"e' - M e": str(gr.reduce((gr.C - 1) * rate - M * e)),
             "1'e": str(gr.ones_dot(e)), "1'M x": str(gr.ones_dot(M * gr.Xi)),
             "D phi + g - Delta": str(sp.simplify(gr.D * gr.Phi + gr.G_VEC - delta))}
    lam_m = gr.mode_eigenvalue(M, m_, n_)
    re = sp.expand(sp.re(lam_m))
    re_s = sp.simplify(re.subs(sp.cos(2 * sp.pi * m_ / n_), 1 - 2 * S_))
    dval, gap_steps = _splay_gap()
    return {"K": K, "steps": steps, "lam": lam_m, "re": re, "re_s": re_s,
            "stable": re_s.is_negative, "gap_steps": gap_steps,
            "limit": Om_ if version == 1 else sp.simplify(f * dval),
            "slow": _slowest_rate(K), "exact_rate": K * (1 - sp.cos(2 * sp.pi / n_))}


def _prop12(version: int, a: Mapping[str, Any]) -> Result:
    der = _prop12_derivation(version, a["K_phi"])
    K, steps, lam_m, re, re_s, stable = (der[k] for k in ("K", "steps", "lam", "re", "re_s",
                                                           "stable"))
    limit, slow, exact_rate, gap_steps = der["limit"], der["slow"], der["exact_rate"], \
        der["gap_steps"]
    proof_ok = all(v == "0" for v in steps.values())
    loc = {"n": n_, "s": s_, "Omega": Om_, "K_phi": K}
    lim_ok = _same(sp.sympify(a["limit"], locals=loc), limit)
    rate_ok = _same(sp.sympify(a["rate"], locals=loc), exact_rate)
    ev = {"steps_all_n": steps, "spectrum": str(lam_m), "real_part": str(re),
          "real_part_with_S=sin^2(pi m/n)": str(re_s), "negative_under_domain": str(stable),
          "slowest_mode": slow, "splay_gap": gap_steps, "derived_limit": str(limit),
          "radius": "rho^r -> R by eq2-radius",
          "scope": "fixed indexing (Appendix); the sorted planner equals it while the "
                   "order holds (order-v1, order-v2)"}
    methods = ("sympy", "group-ring", "dft")
    if not proof_ok:
        return Result("open", methods, ev)
    if not (lim_ok and rate_ok):
        c = _case(version)
        meas = _measured(c, 60.0)
        meas["asserted_limit"] = _num(a["limit"], n=3, s=c.s, Omega=c.Omega)
        meas["asserted_rate"] = _num(a["rate"], n=3, K_phi=c.K_phi)
        meas["exact_rate"] = float(exact_rate.subs({K: c.K_phi, n_: 3}))
        meas["wrong"] = [k for k, ok in (("limit", lim_ok), ("rate", rate_ok)) if not ok]
        return Result("refuted", methods, ev, counterexample=meas)
    if stable is not True:
        w = gr.witness(a["K_phi"])
        c = _case(version, K_phi=w)
        return Result("conditional", methods, ev, condition="K_phi > 0",
                      counterexample=_measured(c, 30.0))
    return Result("proved", methods, ev)


# ------------------------------------------------------------------------------- Prop 3
def _v3_rates(K: sp.Expr, KO: sp.Expr) -> dict[str, sp.Expr]:
    """(e_Omega, e_phi) and their rates from Eqs. (5)-(6), in the group ring."""
    xi_bar_vec = gr.Xi.subs(gr.P, 1) / n_  # mean of xi: 1'xi / n
    e_phi = (gr.C - 1) * gr.Phi + gr.B_VEC
    e_Om = gr.Omega_v + gr.Xi - xi_bar_vec * gr.ONE
    dphi = gr.Omega_v + K * e_phi + gr.Xi
    return {"e_phi": e_phi, "e_Omega": e_Om, "e_phi'": (gr.C - 1) * dphi,
            "e_Omega'": KO * e_phi, "xi_bar": xi_bar_vec}


def _prop3(a: Mapping[str, Any]) -> Result:
    K = gr.gain_symbol("K_phi", a["K_phi"])
    KO = gr.gain_symbol("K_Omega", a["K_Omega"])
    r = _v3_rates(K, KO)
    # the error dynamics as a block of circulants, (e_Omega, e_phi)' = block (e_Omega, e_phi),
    # each row checked against the rates of Eqs. (5)-(6) in the group ring
    block = ((sp.Integer(0), KO), (gr.C - 1, K * (gr.C - 1)))
    state = (r["e_Omega"], r["e_phi"])
    steps = {f"{name}' - block row": str(gr.reduce(rate - sum(c * x for c, x in
                                                              zip(row, state, strict=True))))
             for name, rate, row in (("e_Omega", r["e_Omega'"], block[0]),
                                     ("e_phi", r["e_phi'"], block[1]))}
    steps["1'e_phi"] = str(gr.ones_dot(r["e_phi"]))
    steps["1'e_Omega - 1'Omega^r"] = str(gr.ones_dot(r["e_Omega"] - gr.Omega_v))
    proof_ok = all(v == "0" for v in steps.values())
    mu = gr.mode_eigenvalue(gr.C - 1, m_, n_)
    mpos = sp.Symbol("m_k", positive=True)  # -mu on the modes m != 0 mod n
    # the block on mode m: every circulant by its eigenvalue there (the Lemma's B = C - I)
    A_mode = sp.Matrix([[gr.mode_eigenvalue(c, m_, n_) for c in row] for row in block])
    A_m = sp.simplify(A_mode.subs(sp.cos(2 * sp.pi * m_ / n_), 1 - mpos))
    cp = sp.expand((lam * sp.eye(2) - A_m).det())
    c1, c0 = cp.coeff(lam, 1), cp.coeff(lam, 0)
    hurwitz = (c1.is_positive is True) and (c0.is_positive is True)
    A0 = sp.simplify(A_mode.subs(m_, 0))  # the critical mode m = 0
    _, J = A0.jordan_form()
    jordan = {"algebraic": 2, "geometric": int(2 - A0.rank()),
              "blocks": str(J.tolist())}
    # critical mode: 1'e_Omega' = K_Omega 1'e_phi = 0, 1'e_phi' = 0: the mean of e_Omega
    # is conserved and equals mean(Omega^r(0)); the limit rate is xi_bar + that mean
    Om0_mean = sp.Symbol("Omega0_mean", real=True)
    limit = xibar + (Om0_mean if a["Omega0_mean"] == "any" else 0)
    loc = {"xi_bar": xibar, "n": n_, "xi_sum": n_ * xibar}
    asserted = sp.sympify(a["limit"], locals=loc)
    ev = {"steps_all_n": steps, "mode_eigenvalue_C-I": str(mu),
          "mode_block(e_Omega,e_phi)": str(A_m.tolist()), "char_poly": str(cp),
          "hurwitz_coefficients": [str(c1), str(c0)], "hurwitz": bool(hurwitz),
          "critical_mode_jordan": jordan,
          "invariance": "1'e_phi' = 0 and 1'e_Omega' = K_Omega 1'e_phi = 0; 1'e_Omega(0) = "
                        "1'Omega^r(0)", "derived_limit": str(limit)}
    methods = ("sympy", "group-ring", "lemma", "jordan")
    if not proof_ok or jordan["geometric"] != 1:
        return Result("open", methods, ev)
    if not _same(asserted, limit.subs(Om0_mean, 0)):
        c = _case(3)
        meas = _measured(c, 200.0)
        meas["asserted_limit"] = _num(a["limit"], n=3, xi_bar=float(np.mean(c.xi)))
        return Result("refuted", methods, ev, counterexample=meas)
    if not hurwitz:
        c = _case(3, K_phi=gr.witness(a["K_phi"]) if a["K_phi"] != "positive" else 1.0,
                  K_Omega=gr.witness(a["K_Omega"]) if a["K_Omega"] != "positive" else 0.5)
        return Result("conditional", methods, ev, condition="K_phi > 0 and K_Omega > 0",
                      counterexample=_measured(c, 200.0))
    if not _same(asserted, limit):
        c = _case(3, Omega0=(0.3, 0.0, 0.0))
        meas = _measured(c, 200.0)
        meas["asserted_limit"] = float(np.mean(c.xi))
        return Result("conditional", methods, ev, condition="1'Omega^r(0) = 0 (Eq. (5))",
                      counterexample=meas)
    return Result("proved", methods, ev)


def _block_order(a: Mapping[str, Any]) -> Result:
    K, KO = sp.Symbol("K_phi", positive=True), sp.Symbol("K_Omega", positive=True)
    r = _v3_rates(K, KO)
    rates = {"e_phi": r["e_phi'"], "e_Omega": r["e_Omega'"]}
    order = list(a["order"])
    Mx = [[gr.parse(x, K_phi=K, K_Omega=KO) for x in row] for row in a["matrix"]]
    res = [gr.reduce(rates[order[i]] - sum(Mx[i][j] * r[order[j]] for j in range(2)))
           for i in range(2)]
    ok = all(sp.simplify(x) == 0 for x in res)
    ev = {"order": order, "matrix": [list(x) for x in a["matrix"]],
          "residuals_all_n": [str(x) for x in res],
          "other_typos": "'(C - I)(Omega^r + u)' must read (C - I)(Omega^r + xi); "
                         "'Omega_d(0) = 0' in (A.3) must read Omega^r(0) = 0"}
    if ok:
        return Result("proved", ("sympy", "group-ring"), ev)
    n, kp, ko = 2, 1.0, 0.5
    C, _, b, _ = ring(n)
    L = C - np.eye(n)
    phi, Om, xi = np.array([0.3, 2.0]), np.array([0.5, -0.5]), np.array([1.0, 0.0])
    e = {"e_phi": L @ phi + b, "e_Omega": Om + xi - xi.mean()}
    de = {"e_phi": L @ (Om + kp * e["e_phi"] + xi), "e_Omega": ko * e["e_phi"]}
    num = [[gr.to_matrix(x.subs({K: kp, KO: ko}), n) for x in row] for row in Mx]
    stacked = np.concatenate([e[o] for o in order])
    Mnum = np.block(num)
    cx = {"n": n, "K_phi": kp, "K_Omega": ko, "phi": phi.tolist(), "Omega_r": Om.tolist(),
          "xi": xi.tolist(), "derived_rates": np.concatenate([de[o] for o in order]).tolist(),
          "matrix_times_e": (Mnum @ stacked).tolist()}
    return Result("refuted", ("sympy", "group-ring"), ev, counterexample=cx)


def _eigen_relation(a: Mapping[str, Any]) -> Result:
    K, KO = sp.Symbol("K_phi", positive=True), sp.Symbol("K_Omega", positive=True)
    m = sp.Symbol("m_k", positive=True)  # mu = -m_k < 0 on the modes m != 0 mod n
    cp = sp.Poly(lam**2 + K * m * lam + KO * m, lam)
    ssum, prod = -cp.all_coeffs()[1], cp.all_coeffs()[2]
    same_sign = (ssum.is_negative is True) and (prod.is_positive is True)
    disc = sp.factor(K**2 * m**2 - 4 * KO * m)
    re_complex = ssum / 2
    ev = {"char_poly(mu=-m_k)": str(cp.as_expr()), "sum_of_roots": str(ssum),
          "product_of_roots": str(prod), "discriminant": str(disc),
          "real_part_if_complex": str(re_complex),
          "same_sign": "both roots have negative real part (sum < 0, product > 0)"}
    if not (same_sign and a["same_sign"]):
        return Result("open", ("sympy",), ev)
    if a["factor"] is None:
        return Result("proved", ("sympy",), ev)
    fac = sp.sympify(a["factor"], locals={"K_phi": K, "K_Omega": KO})
    gap = sp.simplify(re_complex - fac * (-m))  # Re lambda - factor mu, complex roots
    ksol = [s for s in sp.solve(gap, K) if s.is_positive] if gap != 0 else []
    underdamped = a["assume"] == "underdamped"
    ev["Re_lambda - factor*mu (complex roots)"] = str(gap)
    ev["distinct_real_roots"] = "real parts differ when disc > 0: no common factor"
    if gap == 0 and underdamped:
        return Result("proved", ("sympy",), ev)
    if gap != 0 and not ksol:
        kv = 1.0
    else:
        kv = float(ksol[0]) if ksol else 1.0
    n, ko = 4, kv**2 / 4  # m_max = 2 at n = 4: disc = 4 K^2 - 8 K_O > 0
    C, _, _, _ = ring(n)
    L = C - np.eye(n)
    At = np.block([[np.zeros((n, n)), ko * np.eye(n)], [L, kv * L]])
    mus = np.linalg.eigvalsh(L)
    fv = float(fac.subs({K: kv, KO: ko}))
    cx = {"n": n, "K_phi": kv, "K_Omega": ko, "eig_C-I": sorted(float(x) for x in mus),
          "real_parts_A_tilde": sorted(float(z.real) for z in np.linalg.eigvals(At)),
          "factor_times_mu": sorted(fv * float(x) for x in mus)}
    if gap != 0 and not ksol:
        return Result("refuted", ("sympy", "numeric"), ev, counterexample=cx)
    cond = "K_phi^2 (1 - cos(2 pi floor(n/2)/n)) <= 4 K_Omega (every mode complex)"
    if ksol:
        cond += f" and K_phi = {ksol[0]} (the factor is K_phi/2 in general)"
    return Result("conditional", ("sympy", "numeric"), ev, condition=cond, counterexample=cx)


def _smallest(a: Mapping[str, Any]) -> Result:
    k = sp.Symbol("k", integer=True, nonnegative=True)
    x = sp.Symbol("x", real=True)
    eig = gr.mode_eigenvalue(gr.C - 1, m_, n_)
    # cos(2 pi x) decreases on [0, 1/2] and is symmetric about 1/2: the smallest
    # eigenvalue is at the m with m/n nearest 1/2, m = floor(n/2)
    fam = {"even": (2 * k, sp.simplify(eig.subs({m_: k, n_: 2 * k}))),
           "odd": (2 * k + 1, sp.simplify(eig.subs({m_: k, n_: 2 * k + 1})))}
    ev = {"eigenvalue": str(eig), "d/dx cos(2 pi x)": str(sp.diff(sp.cos(2 * sp.pi * x), x)),
          "cos(2 pi (1 - x)) - cos(2 pi x)": str(sp.simplify(
              sp.cos(2 * sp.pi * (1 - x)) - sp.cos(2 * sp.pi * x))),
          "minimum_n=2k": str(fam["even"][1]), "minimum_n=2k+1": str(fam["odd"][1])}
    asserted = sp.sympify(a["min_eig"], locals={"n": n_})
    holds, fails = [], {}
    for name, (nk, val) in fam.items():
        diff = sp.simplify(asserted.subs(n_, nk) - val)
        if diff == 0:
            holds.append(name)
        else:
            kk = next(j for j in range(1, 6) if abs(float(diff.subs(k, j))) > 1e-12)
            fails[name] = {"n": int(nk.subs(k, kk)), "asserted": float(asserted.subs(n_, nk)
                                                                      .subs(k, kk)),
                           "smallest_eigenvalue": float(val.subs(k, kk))}
    need = {"all": ["even", "odd"], "even": ["even"], "odd": ["odd"]}[a["n_domain"]]
    ev["holds_for"] = holds
    if all(f in holds for f in need):
        return Result("proved", ("sympy", "dft"), ev)
    bad = next(iter(f for f in need if f not in holds))
    if any(f in holds for f in need):
        return Result("conditional", ("sympy", "dft"), ev, condition=f"n {holds[0]}",
                      counterexample=fails[bad])
    return Result("refuted", ("sympy", "dft"), ev, counterexample=fails[bad])


_RATE = "K_phi*(1 - cos(2*pi/n))"
_DOUBLE = "2*K_phi*(1 - cos(2*pi/n))"
_G = "K_phi > 0"
_RATE_MUTANTS = (mutant("decay rate doubled", rate=_DOUBLE),
                 mutant("gain domain weakened to K_phi >= 0", K_phi="nonnegative"))
CLAIMS = (
    Claim("lemma", "Appendix, Lemma", "roots of lambda^2 - k2 mu lambda - k1 mu are eigenvalues "
          "of [[0, k1 I], [B, k2 B]] with eigenvectors (k1 u, lambda u)", _lemma,
          {"quadratic": "lam**2 - k2*mu*lam - k1*mu", "eigvec": ("k1", "lam")},
          (mutant("sign of the k2 term flipped", quadratic="lam**2 + k2*mu*lam - k1*mu"),
           mutant("sign of the k1 term flipped", quadratic="lam**2 - k2*mu*lam + k1*mu"),
           mutant("eigenvector components swapped", eigvec=("lam", "k1"))),
          {"n": "all n >= 1 (any n x n B)", "gains": "k1, k2 != 0"}),
    Claim("prop1", "Sec. 4, Prop. 1", "(2),(3): rho^r -> R, phi^r -> bar phi^r, phi^r' -> Omega "
          "exponentially for any R, Omega, initial phases", lambda a: _prop12(1, a),
          {"limit": "Omega", "rate": _RATE, "K_phi": "positive"},
          (mutant("limit rate 2 Omega", limit="2*Omega"), *_RATE_MUTANTS),
          {"n": ALL_N, "gains": _G}, ("eq2-radius", "circulant-spectra"), cost=0.8),
    Claim("prop2", "Sec. 4, Prop. 2", "(2),(4): rho^r -> R, phi^r -> bar phi^r, phi^r' -> "
          "2pi/(ns) exponentially for any R, s, initial phases", lambda a: _prop12(2, a),
          {"limit": "2*pi/(n*s)", "rate": _RATE, "K_phi": "positive"},
          (mutant("limit rate 2 pi/s (n dropped)", limit="2*pi/s"), *_RATE_MUTANTS),
          {"n": ALL_N, "gains": "K_phi > 0, s > 0"}, ("eq2-radius", "circulant-spectra"), cost=1.8),
    Claim("prop3", "Sec. 4, Prop. 3", "(2),(5-6): rho^r -> R, phi^r -> bar phi^r, "
          "phi^r' -> mean xi exponentially for any R and initial phases", _prop3,
          {"limit": "xi_bar", "K_phi": "positive", "K_Omega": "positive",
           "Omega0_mean": "0"},
          (mutant("limit is the sum of the xi", limit="xi_sum"),
           mutant("Omega^r(0) = 0 dropped", Omega0_mean="any"),
           mutant("gain domain weakened to K_Omega >= 0", K_Omega="nonnegative")),
          {"n": ALL_N, "gains": "K_phi > 0, K_Omega > 0"},
          ("eq2-radius", "lemma", "circulant-spectra")),
    Claim("prop3-block-order", "Appendix, proof of Prop. 3", "e = (e_phi, e_Omega) obeys "
          "e' = [[0, K_Omega I], [C-I, K_phi(C-I)]] e", _block_order,
          {"order": ("e_phi", "e_Omega"),
           "matrix": (("0", "K_Omega"), ("C - I", "K_phi*(C - I)"))},
          (mutant("state read as (e_Omega, e_phi)", order=("e_Omega", "e_phi")),
           mutant("matrix permuted to the stated order",
                  matrix=(("K_phi*(C - I)", "C - I"), ("K_Omega", "0")))),
          {"n": "all n >= 1 (symbolic)", "gains": "K_phi, K_Omega > 0"}),
    Claim("prop3-eigen-relation", "Appendix, proof of Prop. 3", "real parts of the eigenvalues "
          "of A_tilde have the sign of those of C - I and are related to them by a 1/2 factor",
          _eigen_relation, {"same_sign": True, "factor": "1/2", "assume": "none"},
          (mutant("sign part only (no factor)", factor=None),
           mutant("factor K_phi/2, modes underdamped", factor="K_phi/2", assume="underdamped"),
           mutant("factor -1/2", factor="-1/2")),
          {"n": "all n >= 2 (mode m_k symbolic)", "gains": "K_phi, K_Omega > 0"},
          ("lemma", "circulant-spectra")),
    Claim("prop3-smallest-eigenvalue", "Appendix, proof of Prop. 3",
          "the smallest eigenvalue of C - I is -2", _smallest,
          {"min_eig": "-2", "n_domain": "all"},
          (mutant("n-domain restricted to even n", n_domain="even"),
           mutant("closed form cos(2 pi floor(n/2)/n) - 1",
                  min_eig="cos(2*pi*floor(n/2)/n) - 1"),
           mutant("value -1", min_eig="-1")),
          {"n": "all n >= 1 (n = 2k and n = 2k + 1, k symbolic)", "gains": "none"},
          ("circulant-spectra",)),
)
