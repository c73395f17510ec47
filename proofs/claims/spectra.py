"""Claims on the Appendix's circulant matrices, vectors b, g and their spectra, for every n.

Computations in ``R_n = Q[P]/(P^n - 1)`` with n symbolic (:mod:`proofs.groupring`). An
identity that fails as a Laurent identity may still hold for some n: its residual
``rho(P) e_1`` vanishes in ``R_n`` iff ``rho(w^m) = 0`` for every n-th root of unity
``w^m`` (DFT), i.e. iff every n-th root of unity is a root of ``rho`` - which this module
decides from the roots of ``rho`` (the exceptional n are the orders of roots of unity among
them, and n qualifies iff all its n-th roots are there).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy as sp

from proofs import circulant as circ
from proofs import groupring as gr
from proofs.registry import Claim, Result, mutant

ALL_N = "all n >= 1 (symbolic, group ring)"


def _exceptional_n(rho: sp.Expr) -> list[int]:
    """The n for which ``rho(P) e_1 = 0`` in ``R_n`` (``rho`` a nonzero Laurent polynomial).

    The n-th roots of unity must all be roots of ``rho``: n <= number of distinct roots
    of unity among the roots of ``rho``, so only finitely many n are candidates."""
    num = sp.numer(sp.together(sp.expand(rho)))
    poly = sp.Poly(num, gr.P)
    roots = set(sp.roots(poly, gr.P).keys())
    unity = [r for r in roots if sp.simplify(sp.Abs(r) - 1) == 0]
    out = []
    for n in range(1, len(unity) + 1):
        need = {sp.simplify(sp.exp(2 * sp.pi * sp.I * k / n).rewrite(sp.cos)) for k in range(n)}
        have = {sp.simplify(sp.sympify(r).rewrite(sp.cos)) for r in unity}
        if all(any(sp.simplify(x - y) == 0 for y in have) for x in need):
            out.append(n)
    return out


def admissible_from() -> int:
    """The smallest n for which the Appendix's printed rows ``(0 1/2 0..0 1/2)`` are the ring
    matrices (below it the row's two 1/2 entries coincide or vanish): verdicts on the
    Appendix's statements are over n >= this bound, computed from :mod:`proofs.circulant`."""
    return next(n for n in range(1, 8) if all(circ.C_literal(m) == circ.C(m)
                                              for m in range(n, n + 4)))


def _circulant(taps: Mapping[Any, str]) -> sp.Expr:
    return gr.taps({int(k): sp.sympify(v) for k, v in taps.items()})


def _vec(entries: Mapping[str, str]) -> sp.Expr:
    return gr.vector({k: sp.sympify(v) for k, v in entries.items()})


def _definitions(a: Mapping[str, Any]) -> Result:
    Cm, Dm = _circulant(a["C_taps"]), _circulant(a["D_taps"])
    bv, gv = _vec(a["b"]), _vec(a["g"])
    bar, delta = gr.neighbour_vectors(gr.Phi)
    res = {"C phi + b - bar phi": sp.simplify(gr.reduce(Cm * gr.Phi + bv - bar)),
           "D phi + g - Delta": sp.simplify(gr.reduce(Dm * gr.Phi + gv - delta))}
    bad = {k: v for k, v in res.items() if v != 0}
    ev = {"residuals_all_n": {k: str(v) for k, v in res.items()},
          "wrap_rule": "succ = P phi + 2 pi e_n, pred = P^-1 phi - 2 pi e_1",
          "corrected": "C = (P + P^T)/2, D = (P - P^T)/2 (first row (0, 1/2, 0..0, -1/2)); "
                       "coinciding entries added: n=2 C=[[0,1],[1,0]], D=0; n=1 C=[1], D=0, "
                       "b=0, g=2pi",
          "C_literal_fails_for_n": [n for n in (1, 2) if not
                                    circ.C_literal(n) == circ.C(n)]}
    if not bad:
        return Result("proved", ("sympy", "group-ring"), ev)
    n = 3
    phi = np.array([0.0, 1.0, 2.5])
    pred = np.roll(phi, 1) - 2 * np.pi * (np.arange(n) == 0)
    succ = np.roll(phi, -1) + 2 * np.pi * (np.arange(n) == n - 1)
    num = {"C phi + b - bar phi": (gr.to_matrix(Cm, n) @ phi
                                   + gr.to_matrix(bv, n)[:, 0] - (succ + pred) / 2),
           "D phi + g - Delta": (gr.to_matrix(Dm, n) @ phi
                                 + gr.to_matrix(gv, n)[:, 0] - (succ - pred) / 2)}
    cx = {"n": n, "phi": phi.tolist(), "failing": sorted(bad),
          **{k: v.tolist() for k, v in num.items()}}
    return Result("refuted", ("sympy", "group-ring"), ev, counterexample=cx)


_IDENTITIES = {
    "(C-I)1 = 0": lambda C, D, b, g: (C - 1) * gr.ONE,
    "1'(C-I) = 0": lambda C, D, b, g: gr.ones_dot((C - 1) * gr.Xi),
    "D1 = 0": lambda C, D, b, g: D * gr.ONE,
    "1'b = 0": lambda C, D, b, g: gr.ones_dot(b),
    "1'g = 0": lambda C, D, b, g: gr.ones_dot(g),
    "(C-I)D = D(C-I)": lambda C, D, b, g: (C - 1) * D * gr.Xi - D * ((C - 1) * gr.Xi),
    "(C-I)g - Db = 0": lambda C, D, b, g: (C - 1) * g - D * b,
}


def _identities(a: Mapping[str, Any]) -> Result:
    Dm = _circulant(a["D_taps"])
    res = {k: sp.simplify(gr.reduce(_IDENTITIES[k](gr.C, Dm, gr.B_VEC, gr.G_VEC)))
           for k in a["identities"]}
    ev = {"residuals_all_n": {k: str(v) for k, v in res.items()},
          "commute": "C and D are Laurent polynomials in P: the ring is commutative",
          "kernel": "ker(C - I) = span{1}: the eigenvalue cos(2 pi m/n) - 1 is 0 only for "
                    "m = 0 mod n (circulant-spectra)"}
    bad = {k: v for k, v in res.items() if v != 0}
    if not bad:
        return Result("proved", ("sympy", "group-ring"), ev)
    exc = {}
    for k, v in bad.items():
        exc[k] = _exceptional_n(v) if v.has(gr.P) or not v.is_number else []
        if v.has(gr.ONE) or v.has(gr.n_pos):
            exc[k] = []
    ev["holds_only_for_n"] = exc
    lo = admissible_from()
    # the admissible n at which every failing identity still holds (finitely many)
    ns = sorted(set.intersection(*(set(exc[k]) for k in bad)) if all(exc[k] for k in bad)
                else set())
    held = [m for m in ns if m >= lo]
    ev["admissible_n"] = f"n >= {lo} (the printed rows are the ring matrices)"
    name = next(iter(bad))
    n = next(m for m in range(lo, lo + 10) if m not in exc[name])
    val = bad[name]
    if val.has(gr.P):
        cx_val = (gr.to_matrix(val, n)[:, 0]).tolist()
    else:
        cx_val = str(val.subs(gr.n_pos, n))
    cx = {"n": n, "identity": name, "D_taps": dict(a["D_taps"]), "value": cx_val}
    methods = ("sympy", "group-ring", "roots-of-unity")
    if held:
        return Result("conditional", methods, ev,
                      condition=f"n in {held} (the failing identities {sorted(bad)} hold "
                                f"there and at no other admissible n; fails at n = {n})",
                      counterexample=cx)
    ev["holds_at_admissible_n"] = "none: false as printed for every admissible n"
    return Result("refuted", methods, ev, counterexample=cx)


def _spectra(a: Mapping[str, Any]) -> Result:
    m, n = gr.m_sym, gr.n_sym
    K, KO = sp.Symbol("K_phi", positive=True), sp.Symbol("K_Omega", positive=True)
    lam = sp.Symbol("lam")
    derived = {"C-I": gr.mode_eigenvalue(gr.C - 1), "D": gr.mode_eigenvalue(gr.D)}
    loc = {"m": m, "n": n, "K_phi": K, "K_Omega": KO, "lam": lam}
    ok = {}
    for key in ("C-I", "D"):
        diff = sp.simplify(sp.expand_complex(sp.sympify(a[f"eig_{key}"], locals=loc)
                                             - derived[key]))
        ok[key] = diff == 0
    # Version 3 block: eigenvalues are the roots of the Lemma's quadratic with mu = eig(C-I)
    mu = derived["C-I"]
    quad = sp.sympify(a["v3_quadratic"], locals={**loc, "mu": mu})
    block = sp.Matrix([[0, KO], [mu, K * mu]])
    ok["v3"] = sp.simplify(sp.expand(quad - block.charpoly(lam).as_expr())) == 0
    proof = gr.dft_proof()
    # the closed forms of proofs.circulant (Props. 1-3's eigenvalue formulas, which the
    # notebooks and fft_check read) must be the derived spectra too, for symbolic m and n
    code = {"C-I": circ.eig_C_minus_I(m, n), "D": circ.eig_D(m, n)}
    code_ok = {key: sp.simplify(sp.expand_complex(code[key] - derived[key])) == 0
               for key in code}
    ev = {"eigvec": "v_m = (w^{m k})_k, w = exp(2 pi i/n), m = 0..n-1",
          "dft_steps": proof, "C-I": str(derived["C-I"]), "D": str(derived["D"]),
          "D_printed": str(-derived["D"]), "version3_block": str(block.tolist()),
          "version3_charpoly": str(block.charpoly(lam).as_expr()),
          "asserted_matches": ok, "code_closed_forms_match": code_ok}
    steps_ok = proof["row"] == "0" and proof["wrap"] == "0" and proof["orthogonality"] == "0"
    if not steps_ok or not all(code_ok.values()):
        return Result("open", ("sympy", "dft"), ev)
    if all(ok.values()):
        return Result("proved", ("sympy", "dft", "group-ring"), ev)
    n0 = 5
    vals = {m: 1, n: n0, K: 1.0, KO: 0.3}
    num = {"C-I": np.sort(np.linalg.eigvals(gr.to_matrix(gr.C - 1, n0)).real),
           "D": np.sort(np.linalg.eigvals(gr.to_matrix(gr.D, n0)).imag)}
    asserted = {k: complex(sp.sympify(a[f"eig_{k}"], locals=loc).subs(vals))
                for k in ("C-I", "D")}
    cx = {"n": n0, "m": 1, "wrong": [k for k, v in ok.items() if not v],
          "asserted_at_m=1": {k: str(v) for k, v in asserted.items()},
          "numeric_spectra": {k: v.tolist() for k, v in num.items()}}
    return Result("refuted", ("sympy", "dft"), ev, counterexample=cx)


def _block_reduction(a: Mapping[str, Any]) -> Result:
    """The real Fourier basis block-diagonalises every circulant (the reduced and all-n
    Lyapunov certificates rest on it), proved with j, k, n symbols."""
    j, k = sp.symbols("j k", integer=True)
    n = gr.n_sym
    th = 2 * sp.pi * k / n
    c_j, s_j = sp.cos(th * j), sp.sin(th * j)
    # (P x)_j = x_{j+1}: P c = cos(th) c - sin(th) s, P s = sin(th) c + cos(th) s
    Pc = sp.cos(th * (j + 1)) - (sp.cos(th) * c_j - sp.sin(th) * s_j)
    Ps = sp.sin(th * (j + 1)) - (sp.sin(th) * c_j + sp.cos(th) * s_j)
    wrap = sp.cos(th * n) - 1, sp.sin(th * n)  # row n wraps to row 0
    rot = sp.Matrix([[sp.cos(th), sp.sin(th)], [-sp.sin(th), sp.cos(th)]])  # P on (c, s)
    Pinv = rot.T
    blk = {"C-I": sp.simplify((rot + Pinv) / 2 - sp.eye(2)), "D": sp.simplify((rot - Pinv) / 2)}
    loc = {"theta": th}
    asserted = {key: sp.Matrix(sp.sympify(a[f"block_{key}"], locals=loc)) for key in blk}
    match = {key: sp.simplify(asserted[key] - blk[key]) == sp.zeros(2) for key in blk}
    steps = {"P c - (cos c - sin s)": str(sp.simplify(sp.expand_trig(Pc))),
             "P s - (sin c + cos s)": str(sp.simplify(sp.expand_trig(Ps))),
             "wrap": [str(sp.simplify(w)) for w in wrap]}
    ortho = gr.dft_proof()["orthogonality"]
    ev = {"steps": steps, "orthogonality(geometric sums)": ortho,
          "P_on_(c_k,s_k)_as_columns": str(rot.tolist()),
          "blocks": {key: str(v.tolist()) for key, v in blk.items()}, "asserted_matches": match,
          "consequence": "Q'AQ = blockdiag(A_k) for every circulant A and the orthonormal "
                         "real Fourier basis Q, so A'P + PA + 2 alpha P <= 0 with P = Q "
                         "blockdiag(P_k) Q' holds iff it holds per block (ring.mode_blocks)"}
    ok_steps = steps["P c - (cos c - sin s)"] == "0" and steps["P s - (sin c + cos s)"] == "0" \
        and steps["wrap"] == ["0", "0"] and ortho == "0"
    if not ok_steps:
        return Result("open", ("sympy",), ev)
    if all(match.values()):
        return Result("proved", ("sympy", "trig-identities"), ev)
    from proofs.lyapunov import ring

    nn, kk = 7, 2
    U, kcol, _ = ring.real_fourier_basis(nn)
    Q = U[:, [2 * (kk - 1), 2 * (kk - 1) + 1]]
    thv = float(2 * np.pi * kk / nn)
    num = {key: (Q.T @ gr.to_matrix(gr.C - 1 if key == "C-I" else gr.D, nn) @ Q).tolist()
           for key in blk}
    cx = {"n": nn, "k": kk, "restriction": num,
          "asserted": {key: np.array(asserted[key].subs(sp.Symbol("theta"), thv)
                                     .subs(th, thv), dtype=float).tolist() for key in blk}}
    return Result("refuted", ("sympy",), ev, counterexample=cx)


def _ring_laplacian(n_case: str, w: sp.Expr) -> sp.Expr:
    """Laplacian of the simple undirected ring with edge weight w, as a circulant:
    ``w (2 - P - 1/P)`` for n >= 3 (n = 2: one edge, ``w (1 - P)``; n = 1: no edge, 0)."""
    return {"n>=3": w * (2 - gr.P - 1 / gr.P), "n=2": w * (1 - gr.P), "n=1": sp.Integer(0)}[
        n_case]


def _in_ring(expr: sp.Expr, n_case: str) -> bool:
    """``expr == 0`` in R_n for the case: n >= 3 (Laurent identity), n = 2 (P^2 = 1),
    n = 1 (P = 1)."""
    e = sp.expand(expr)
    if n_case == "n=1":
        return sp.simplify(e.subs(gr.P, 1)) == 0
    if n_case == "n=2":
        return sp.simplify(sp.rem(sp.numer(sp.together(e)), gr.P**2 - 1, gr.P)) == 0
    return sp.simplify(e) == 0


def _footnote3(a: Mapping[str, Any]) -> Result:
    sign, w = sp.sympify(a["sign"]), sp.sympify(a["weight"])
    cases = {"n>=3": 3, "n=2": 2, "n=1": 1}
    holds = {c: _in_ring((gr.C - 1) - sign * _ring_laplacian(c, w), c) for c in cases}
    # a ring needs n >= 2; n = 1 (no edge, C - I = 0 = L) is reported but proves nothing
    need = {"all": ["n>=3", "n=2"], "n >= 3": ["n>=3"]}[a["n_domain"]]
    ev = {"holds": holds, "C-I": str(gr.C - 1),
          "laplacian(n>=3)": str(_ring_laplacian("n>=3", w)),
          "n=2": "the two ring edges coincide: C - I = -L of one edge with weight 1",
          "nsd": "eigenvalues cos(2 pi m/n) - 1 <= 0 (circulant-spectra)"}
    if all(holds[c] for c in need):
        return Result("proved", ("sympy", "group-ring"), ev)
    bad = next(c for c in need if not holds[c])
    n = cases[bad]
    cx = {"n": n, "C-I": gr.to_matrix(gr.C - 1, n).tolist(),
          "sign_times_L": (float(sign) * gr.to_matrix(_ring_laplacian(bad, w), n)).tolist()}
    ok = [c for c in need if holds[c]]
    if ok:
        return Result("conditional", ("sympy", "group-ring"), ev,
                      condition="n != 2, and read with the sign: C - I = -L, L the (positive "
                                "semidefinite) Laplacian of the undirected ring with weights 1/2"
                      if ok == ["n>=3"] else f"{' or '.join(ok)}", counterexample=cx)
    return Result("refuted", ("sympy", "group-ring"), ev, counterexample=cx)


def _footnote4(a: Mapping[str, Any]) -> Result:
    K = sp.Symbol("K_phi", positive=True)
    f = gr.gain_symbol("f", a["f"])
    M = K * (gr.C - 1) + f * gr.D
    asym = sp.simplify(M - M.subs(gr.P, 1 / gr.P))  # M - M^T (transpose: P -> 1/P)
    cases = {"n>=3": 3, "n=2": 2, "n=1": 1}
    holds = {c: _in_ring(asym, c) for c in cases}
    need = {"all": list(cases), "n <= 2": ["n=2", "n=1"]}[a["n_domain"]]
    ev = {"M - M^T": str(asym), "symmetric": holds,
          "what_it_is": "-(Laplacian of the DIRECTED ring) with weight (K_phi + f)/2 towards the "
                        "successor and (K_phi - f)/2 towards the predecessor; nonnegative weights "
                        "iff K_phi >= f = 1/s"}
    if all(holds[c] for c in need):
        return Result("proved", ("sympy", "group-ring"), ev)
    M3 = gr.to_matrix(M.subs({K: 1.0, f: 0.5}), 3)
    cx = {"n": 3, "K_phi": 1.0, "f": 0.5, "matrix": M3.tolist(), "M - M^T": (M3 - M3.T).tolist()}
    # the admissible n are enumerated: only once the symbolic argument has failed
    lo = admissible_from()
    admissible = [c for c in need if cases[c] >= lo]
    ev["admissible_n"] = f"n >= {lo} (the printed rows are the ring matrices)"
    ok = [c for c in need if holds[c]]
    if any(holds[c] for c in admissible):
        return Result("conditional", ("sympy", "group-ring"), ev,
                      condition=f"{' or '.join(c for c in admissible if holds[c])} (symmetric "
                                "there; not symmetric at n = 3)", counterexample=cx)
    # true only where D = 0 (n <= 2, below the admissible n): false as printed
    ev["holds_only_for"] = ok or "no n"
    return Result("refuted", ("sympy", "group-ring"), ev, counterexample=cx)


_PRINTED_D = {1: "-1/2", -1: "1/2"}
_RIGHT_D = {1: "1/2", -1: "-1/2"}
_IDS = ("(C-I)1 = 0", "1'(C-I) = 0", "D1 = 0", "1'b = 0", "(C-I)D = D(C-I)", "(C-I)g - Db = 0")
CLAIMS = (
    Claim("appendix-circulant-definitions", "Appendix, definitions of C, D, b, g",
          "C, D circulant with first rows (0 1/2 0..0 1/2), (0 -1/2 0..0 1/2); with b, g they "
          "give bar phi = C phi + b and Delta = D phi + g", _definitions,
          {"C_taps": {1: "1/2", -1: "1/2"}, "D_taps": _PRINTED_D,
           "b": {"e1": "-pi", "en": "pi"}, "g": {"e1": "pi", "en": "pi"}},
          (mutant("D with the sign that gives Delta", D_taps=_RIGHT_D),),
          {"n": ALL_N, "gains": "none"}),
    Claim("appendix-identities", "Appendix, proofs of Props. 1-2",
          "1'(C-I) = (C-I)1 = 0, 1'b = 0, C-I and D commute, (C-I)g - Db = 0, "
          "ker(C-I) = span{1}", _identities, {"D_taps": _PRINTED_D, "identities": _IDS},
          (mutant("D with the sign that gives Delta", D_taps=_RIGHT_D),
           mutant("printed D, (C-I)g - Db = 0 dropped", identities=_IDS[:-1])),
          {"n": ALL_N, "gains": "none"}, ("circulant-spectra",)),
    Claim("circulant-spectra", "Appendix (implicit)", "closed-form DFT spectra of C - I, D, "
          "K_phi(C-I) + fD and the Version 3 block matrix, for every n", _spectra,
          {"eig_C-I": "cos(2*pi*m/n) - 1", "eig_D": "I*sin(2*pi*m/n)",
           "v3_quadratic": "lam**2 - K_phi*mu*lam - K_Omega*mu"},
          (mutant("eigenvalue of D with the printed sign", eig_D="-I*sin(2*pi*m/n)"),
           mutant("frequency halved in C - I", **{"eig_C-I": "cos(pi*m/n) - 1"}),
           mutant("sign of the K_Omega term", v3_quadratic="lam**2 - K_phi*mu*lam + K_Omega*mu")),
          {"n": ALL_N, "gains": "K_phi, K_Omega > 0"}),
    Claim("dft-block-reduction", "Appendix (implicit; the reduced certificates)",
          "in the real Fourier basis (c_k, s_k) every circulant is block diagonal: C - I acts as "
          "(cos theta_k - 1) I_2 and D as sin theta_k [[0, 1], [-1, 0]]", _block_reduction,
          {"block_C-I": "[[cos(theta) - 1, 0], [0, cos(theta) - 1]]",
           "block_D": "[[0, sin(theta)], [-sin(theta), 0]]"},
          (mutant("D block transposed", block_D="[[0, -sin(theta)], [sin(theta), 0]]"),
           mutant("C - I block with cos(2 theta)",
                  **{"block_C-I": "[[cos(2*theta) - 1, 0], [0, cos(2*theta) - 1]]"})),
          {"n": ALL_N, "gains": "none"}, ("circulant-spectra",), cost=1.5),
    Claim("footnote3-laplacian", "Appendix, footnote 3",
          "C - I is the Laplacian of the undirected ring with weights 1/2 (read: C - I = -L)",
          _footnote3, {"sign": "-1", "weight": "1/2", "n_domain": "all"},
          (mutant("n-domain n >= 3", n_domain="n >= 3"), mutant("sign +1", sign="1"),
           mutant("weight 1/4", weight="1/4")),
          {"n": "all n >= 2 (cases n >= 3 and n = 2 of the simple ring)", "gains": "none"}),
    Claim("footnote4-laplacian", "Appendix, footnote 4",
          "K_phi(C - I) + f D is the Laplacian of the undirected ring with different weights",
          _footnote4, {"f": "positive", "n_domain": "all"},
          (mutant("n-domain n <= 2", n_domain="n <= 2"), mutant("f = 0 (no D term)", f="zero")),
          {"n": "all n >= 1 (cases n >= 3, 2, 1)", "gains": "K_phi > 0, f = 1/s > 0"}),
)
