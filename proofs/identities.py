"""Appendix identities for general n by index calculus, plus exact checks for small n.

Sparse vectors over indices ``1..n`` are dicts keyed by ``("h", k)`` (index ``k``) or
``("t", k)`` (index ``n - k``). For ``n >= N_GENERIC`` the few indices involved never collide,
so a computation that cancels here cancels for *every* such n; ``n < N_GENERIC`` is checked
exactly with the matrices of :mod:`proofs.circulant`.
"""

from __future__ import annotations

import sympy as sp

from proofs import circulant as circ

N_GENERIC = 8
Vec = dict[tuple[str, int], sp.Expr]


def _norm(idx: tuple[str, int]) -> tuple[str, int]:
    side, k = idx
    if side == "h" and k <= 0:  # index k <= 0 is n + k = n - (-k)
        return ("t", -k)
    if side == "t" and k < 0:  # index n - k with k < 0 exceeds n: wraps to -k
        return ("h", -k)
    return idx


def shift(v: Vec, s: int) -> Vec:
    """``(P^s v)_i = v_{i+s}``: the entry at index j moves to index ``j - s``."""
    out: Vec = {}
    for (side, k), c in v.items():
        j = _norm((side, k - s) if side == "h" else (side, k + s))
        out[j] = out.get(j, 0) + c
    return {k: c for k, c in out.items() if sp.simplify(c) != 0}


def add(*vs: tuple[sp.Expr, Vec]) -> Vec:
    out: Vec = {}
    for a, v in vs:
        for k, c in v.items():
            out[k] = out.get(k, 0) + a * c
    return {k: sp.simplify(c) for k, c in out.items() if sp.simplify(c) != 0}


def C_apply(v: Vec) -> Vec:
    return add((sp.Rational(1, 2), shift(v, 1)), (sp.Rational(1, 2), shift(v, -1)))


def D_apply(v: Vec, printed: bool = False) -> Vec:
    sgn = -1 if printed else 1
    return add((sgn * sp.Rational(1, 2), shift(v, 1)), (-sgn * sp.Rational(1, 2), shift(v, -1)))


B: Vec = {("h", 1): -sp.pi, ("t", 0): sp.pi}
G: Vec = {("h", 1): sp.pi, ("t", 0): sp.pi}


def general_n() -> dict[str, str]:
    """Identities for all ``n >= N_GENERIC`` (``"{}"`` = the zero vector / scalar 0).

    ``1'b``, ``(C - I) g - D b``, the same with the printed D, and the V1/V2 gap constants
    ``(P - I) b - 2 pi (C - I) e_n`` and ``(P - I) g - 2 pi D e_n`` of :mod:`proofs.ordering`.
    """
    en: Vec = {("t", 0): sp.Integer(1)}
    out = {
        "1'b": sp.simplify(sum(B.values())),
        "1'g": sp.simplify(sum(G.values())),
        "(C-I)g - Db": add((1, C_apply(G)), (-1, G), (-1, D_apply(B))),
        "(C-I)g - D_printed b": add((1, C_apply(G)), (-1, G), (-1, D_apply(B, printed=True))),
        "(P-I)b - 2pi(C-I)e_n": add((1, shift(B, 1)), (-1, B), (-2 * sp.pi, C_apply(en)),
                                    (2 * sp.pi, en)),
        "(P-I)g - 2pi D e_n": add((1, shift(G, 1)), (-1, G), (-2 * sp.pi, D_apply(en))),
        "row sums C, D (taps)": (sp.Rational(1, 2) + sp.Rational(1, 2),
                                 sp.Rational(1, 2) - sp.Rational(1, 2)),
    }
    return {k: str(v) for k, v in out.items()}


def exact_small_n(n: int) -> dict[str, bool]:
    """The same identities and the matrix facts, exactly, for one ``n``."""
    Cn, Dn, Dp, bn, gn = circ.C(n), circ.D(n), circ.D_printed(n), circ.b(n), circ.g(n)
    I, one, z = sp.eye(n), sp.ones(n, 1), sp.zeros(n, 1)
    L = Cn - I
    phi = sp.Matrix(sp.symbols(f"phi1:{n + 1}", real=True))
    bar, delta = circ.neighbour_formulas(list(phi))
    return {
        "C phi + b = bar phi": sp.simplify(Cn * phi + bn - sp.Matrix(bar)) == z,
        "D phi + g = Delta": sp.simplify(Dn * phi + gn - sp.Matrix(delta)) == z,
        "D_printed phi + g = Delta": sp.simplify(Dp * phi + gn - sp.Matrix(delta)) == z,
        "C_literal phi + b = bar phi": sp.simplify(circ.C_literal(n) * phi + bn
                                                   - sp.Matrix(bar)) == z,
        "(C-I)1 = 0": L * one == z, "1'(C-I) = 0": (one.T * L) == z.T,
        "D1 = 0": Dn * one == z, "1'D = 0": (one.T * Dn) == z.T,
        "1'b = 0": sp.simplify((one.T * bn)[0]) == 0,
        "(C-I)D = D(C-I)": L * Dn == Dn * L,
        "(C-I)g - Db = 0": sp.simplify(L * gn - Dn * bn) == z,
        "(C-I)g - D_printed b = 0": sp.simplify(L * gn - Dp * bn) == z,
        "C symmetric": Cn == Cn.T, "D skew": Dn == -Dn.T,
        "rank(C-I) = n-1": L.rank() == n - 1,
    }
