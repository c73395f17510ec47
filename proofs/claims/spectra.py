"""Claims on the Appendix's circulant matrices, vectors b, g and their spectra."""

from __future__ import annotations

import numpy as np
import sympy as sp

from proofs import circulant as circ
from proofs import identities as idn
from proofs.registry import Claim, Result

NS = range(1, 17)


def _definitions() -> Result:
    fails: dict[str, list[int]] = {}
    for n in NS:
        for k, ok in idn.exact_small_n(n).items():
            if not ok:
                fails.setdefault(k, []).append(n)
    corrected_ok = "C phi + b = bar phi" not in fails and "D phi + g = Delta" not in fails
    ev = {"n_checked": [NS.start, NS.stop - 1], "failing_n": fails,
          "corrected": "C = (P + P^T)/2, D = (P - P^T)/2 (first row (0, 1/2, 0..0, -1/2)), "
                       "coinciding entries added: n=2 C=[[0,1],[1,0]], D=0; n=1 C=[1], D=0, "
                       "b=0, g=2pi",
          "corrected_reproduce_wrap_formulas": corrected_ok}
    bad_d = fails.get("D_printed phi + g = Delta", [])
    if corrected_ok and bad_d:
        n = bad_d[0]
        phi = sp.Matrix(sp.symbols(f"phi1:{n + 1}", real=True))
        _, delta = circ.neighbour_formulas(list(phi))
        cx = {"n": n, "D_printed_phi_plus_g": [str(e) for e in circ.D_printed(n) * phi + circ.g(n)],
              "Delta_from_wrap_rule": [str(sp.simplify(e)) for e in delta],
              "C_literal_fails_for_n": fails.get("C_literal phi + b = bar phi", [])}
        return Result("refuted", ("sympy-exact",), ev, counterexample=cx)
    return Result("proved" if corrected_ok else "open", ("sympy-exact",), ev)


def _identities() -> Result:
    gen = idn.general_n()
    small = {n: idn.exact_small_n(n) for n in range(1, idn.N_GENERIC)}
    keys = ["(C-I)1 = 0", "1'(C-I) = 0", "D1 = 0", "1'D = 0", "1'b = 0", "(C-I)D = D(C-I)",
            "(C-I)g - Db = 0", "C symmetric", "D skew", "rank(C-I) = n-1"]
    small_ok = all(small[n][k] for n in small for k in keys)
    gen_ok = (gen["1'b"] == "0" and gen["(C-I)g - Db"] == "{}"
              and gen["(P-I)b - 2pi(C-I)e_n"] == "{}" and gen["(P-I)g - 2pi D e_n"] == "{}")
    printed_fails = [n for n in small if not small[n]["(C-I)g - D_printed b = 0"]]
    ev = {f"general_n_ge_{idn.N_GENERIC}": gen,
          f"exact_n_lt_{idn.N_GENERIC}": {k: all(small[n][k] for n in small) for k in keys},
          "commute": "C and D are polynomials in the shift P, hence commute (all n)",
          "kernel": "ker(C - I) = span{1}: rank n - 1 (exact n < 8; closed-form spectrum, all n)",
          "printed_D_identity_fails_for_n": printed_fails + [f">= {idn.N_GENERIC} (general)"]}
    if small_ok and gen_ok and printed_fails and gen["(C-I)g - D_printed b"] != "{}":
        return Result("conditional", ("sympy-exact", "index-calculus"), ev,
                      condition="D has first row (0, 1/2, 0, ..., 0, -1/2) (the sign that gives "
                                "Delta = D phi + g), or n <= 2; with the printed D, "
                                "(C - I) g - D b = 2 (C - I) g != 0 for every n >= 3",
                      counterexample={"n": printed_fails[0], "identity": "(C - I) g - D b = 0",
                                      "value_with_printed_D":
                                      str(list((circ.C(3) - sp.eye(3)) * circ.g(3)
                                               - circ.D_printed(3) * circ.b(3)))})
    return Result("proved" if small_ok and gen_ok else "open",
                  ("sympy-exact", "index-calculus"), ev)


def _spectra() -> Result:
    gen = circ.prove_dft_general_n()
    exact = {n: circ.cyclotomic_check(n) for n in range(2, 17)}
    rng = np.random.default_rng(20100)
    fft = [circ.fft_check(n, rng) for n in (2, 3, 16, 1000, 10**5, 10**6)]
    ok = (all(v == "0" for v in gen.values()) and all(all(r.values()) for r in exact.values())
          and all(r["max_abs_eig_error"] < 1e-9 and r["max_abs_apply_error"] < 1e-9 for r in fft))
    lam1, lam2 = circ.eig_prop3()
    ev = {"eigvec": "v_m = (w^{m k})_k, w = exp(2 pi i/n), m = 0..n-1",
          "C-I": str(circ.eig_C_minus_I()), "D": str(circ.eig_D()),
          "D_printed": str(-circ.eig_D()), "K_phi(C-I)+fD": str(circ.eig_prop2()),
          "version3_block": [str(lam1), str(lam2)],
          "version3_eigvec": "(K_Omega v_m, lambda v_m) in the order (e_Omega, e_phi)",
          "general_n_residuals": gen, "exact_cyclotomic_n": [2, 16],
          "exact_checks_passed": all(all(r.values()) for r in exact.values()),
          "fft": fft}
    return Result("proved" if ok else "open", ("sympy", "cyclotomic-exact", "fft"), ev)


def _laplacian_simple_ring(n: int, w: sp.Expr) -> sp.Matrix:
    edges = {frozenset((i, (i + 1) % n)) for i in range(n)}
    L = sp.zeros(n)
    for e in edges:
        if len(e) == 2:
            i, j = tuple(e)
            L[i, j] -= w
            L[j, i] -= w
            L[i, i] += w
            L[j, j] += w
    return L


def _footnote3() -> Result:
    half = sp.Rational(1, 2)
    neg = {n: circ.C(n) - sp.eye(n) == -_laplacian_simple_ring(n, half) for n in NS}
    pos = {n: circ.C(n) - sp.eye(n) == _laplacian_simple_ring(n, half) for n in NS}
    fail = [n for n, ok in neg.items() if not ok]
    ev = {"C-I == -L(ring, 1/2) for n": [n for n, ok in neg.items() if ok],
          "C-I == +L(ring, 1/2) for n": [n for n, ok in pos.items() if ok],
          "nsd": "eigenvalues cos(2 pi m/n) - 1 <= 0 (see circulant-spectra)",
          "n=2": "the two ring edges coincide: C - I = -L of one edge with weight 1 "
                 "(a 2-cycle multigraph with two parallel weight-1/2 edges)"}
    if fail == [2]:
        return Result("conditional", ("sympy-exact",), ev,
                      condition="n != 2, and read with the sign: C - I = -L, L the (positive "
                                "semidefinite) Laplacian of the undirected ring with weights 1/2",
                      counterexample={"n": 2, "C-I": str((circ.C(2) - sp.eye(2)).tolist()),
                                      "-L_ring_half": str((-_laplacian_simple_ring(2, half))
                                                          .tolist())})
    return Result("proved" if not fail else "open", ("sympy-exact",), ev)


def _footnote4() -> Result:
    K, f = circ.Kphi, circ.f_sym
    sym = {n: sp.simplify(K * (circ.C(n) - sp.eye(n)) + f * circ.D(n)
                          - (K * (circ.C(n) - sp.eye(n)) + f * circ.D(n)).T) == sp.zeros(n)
           for n in NS}
    M3 = K * (circ.C(3) - sp.eye(3)) + f * circ.D(3)
    same_props = sp.simplify(sp.re(sp.expand_complex(circ.eig_prop2())) - K * circ.eig_C_minus_I())
    ev = {"symmetric_for_n": [n for n, s in sym.items() if s],
          "what_it_is": "-(Laplacian of the DIRECTED ring) with weight (K_phi + f)/2 towards the "
                        "successor and (K_phi - f)/2 towards the predecessor; nonnegative weights "
                        "iff K_phi >= f = 1/s",
          "same_properties_as_K(C-I)": "balanced, kernel span{1} (multiplicity 1), "
                                       "Re(eig) = K_phi (cos(2 pi m/n) - 1) < 0 for m != 0, "
                                       "symmetric part K_phi (C - I) <= 0",
          "Re(eig) - K_phi*eig(C-I)": str(same_props)}
    if [n for n, s in sym.items() if s] == [1, 2]:
        return Result("conditional", ("sympy-exact",), ev,
                      condition="n <= 2 (then D = 0); for n >= 3 and f = 1/s > 0 the matrix is not "
                                "symmetric, so it is no undirected Laplacian",
                      counterexample={"n": 3, "matrix": str(M3.tolist()),
                                      "M - M^T": str((M3 - M3.T).tolist())})
    return Result("proved" if all(sym.values()) else "open", ("sympy-exact",), ev)


CLAIMS = (
    Claim("appendix-circulant-definitions", "Appendix, definitions of C, D, b, g",
          "C, D circulant with first rows (0 1/2 0..0 1/2), (0 -1/2 0..0 1/2); with b, g they "
          "give bar phi = C phi + b and Delta = D phi + g", _definitions),
    Claim("appendix-identities", "Appendix, proofs of Props. 1-2",
          "1'(C-I) = (C-I)1 = 0, 1'b = 0, C-I and D commute, (C-I)g - Db = 0, "
          "ker(C-I) = span{1}", _identities),
    Claim("circulant-spectra", "Appendix (implicit)", "closed-form DFT spectra of C - I, D, "
          "K_phi(C-I) + fD and the Version 3 block matrix, for every n", _spectra),
    Claim("footnote3-laplacian", "Appendix, footnote 3",
          "C - I is the Laplacian of the undirected ring with weights 1/2", _footnote3),
    Claim("footnote4-laplacian", "Appendix, footnote 4",
          "K_phi(C - I) + f D is the Laplacian of the undirected ring with different weights",
          _footnote4),
)
