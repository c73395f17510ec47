"""Exact proof of an all-n family (:mod:`proofs.lyapunov.alln`) in rational arithmetic.

The solver's polynomial coefficients are rounded to rationals (the structural constant
term of Version 3's first piece, ``Q_0 = q0 diag(1, K_Omega / r^2)``, is rebuilt exactly),
the gains and rates are taken as the exact fractions of their floats, and for every piece
``[lo, hi]`` we prove - positive Bernstein coefficients on the cells of an exact
bisection (de Casteljau) - that

* ``Q(sigma) > 0`` and the normalised LMI matrix ``M(sigma) > 0`` for all ``sigma`` in
  ``[lo, hi]`` (a 2 x 2 symmetric polynomial matrix is positive definite on the interval
  iff ``m11 > 0`` and ``det > 0`` there);
* for Version 3's first piece, the constant term of ``M`` vanishes identically, so the
  division by ``sigma`` is exact.

The pieces are contiguous and cover ``[0, hi_last]`` with ``hi_last^2 > 2``, hence every
mode ``sigma_k = sqrt(1 - cos(2 pi k/n))`` of every ``n``: this is a proof for all ``n``
that the error of each version decays at least at the profile rate of its slowest mode.
"""

from __future__ import annotations

from fractions import Fraction
from math import comb

from proofs.lyapunov.alln import Family, Piece

Poly = list[Fraction]  # coefficients, lowest degree first
PMat = list[list[Poly]]


def _q(x: float, den: int = 10**12) -> Fraction:
    return Fraction(float(x)).limit_denominator(den)


def _add(p: Poly, q: Poly) -> Poly:
    length = max(len(p), len(q))
    return [(p[i] if i < len(p) else 0) + (q[i] if i < len(q) else 0) for i in range(length)]


def _mul(p: Poly, q: Poly) -> Poly:
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        if a:
            for j, b in enumerate(q):
                out[i + j] += a * b
    return out


def _scale(p: Poly, k: Fraction | Poly) -> Poly:
    return _mul(p, k if isinstance(k, list) else [k])


def _mmul(A: PMat, B: PMat) -> PMat:
    rows, m, l_ = len(A), len(B), len(B[0])
    out = []
    for i in range(rows):
        row = []
        for j in range(l_):
            acc: Poly = [Fraction(0)]
            for k in range(m):
                acc = _add(acc, _mul(A[i][k], B[k][j]))
            row.append(acc)
        out.append(row)
    return out


def _madd(A: PMat, B: PMat) -> PMat:
    return [[_add(a, b) for a, b in zip(ra, rb, strict=True)] for ra, rb in zip(A, B, strict=True)]


def _mscale(A: PMat, k: Fraction | Poly) -> PMat:
    return [[_scale(a, k) for a in row] for row in A]


def _T(A: PMat) -> PMat:
    return [list(r) for r in zip(*A, strict=True)]


def _bernstein(p: Poly, lo: Fraction, hi: Fraction) -> list[Fraction]:
    """Bernstein coefficients of ``p`` on ``[lo, hi]`` (exact)."""
    d = len(p) - 1
    w = hi - lo
    t: Poly = [Fraction(0)]  # p(lo + w t) in powers of t, by Horner
    for c in reversed(p):
        t = _add(_mul(t, [lo, w]), [c])
    t = (t + [Fraction(0)] * (d + 1))[:d + 1]
    return [sum((Fraction(comb(k, i), comb(d, i)) * t[i] for i in range(k + 1)), Fraction(0))
            for k in range(d + 1)]


def _casteljau(b: list[Fraction]) -> tuple[list[Fraction], list[Fraction]]:
    left, right, cur = [b[0]], [b[-1]], list(b)
    while len(cur) > 1:
        cur = [(x + y) / 2 for x, y in zip(cur, cur[1:], strict=False)]
        left.append(cur[0])
        right.append(cur[-1])
    return left, right[::-1]


def _poly_positive(p: Poly, lo: Fraction, hi: Fraction, depth: int = 40) -> bool:
    """``p(sigma) > 0`` on ``[lo, hi]`` exactly: all Bernstein coefficients positive on
    each cell of a bisection (a sufficient certificate, found for any ``p`` that is
    positive on the closed interval)."""
    while len(p) > 1 and p[-1] == 0:
        p = p[:-1]
    stack = [(_bernstein(p, lo, hi), 0)]
    while stack:
        bc, lev = stack.pop()
        if min(bc) > 0:
            continue
        if bc[0] <= 0 or bc[-1] <= 0 or lev >= depth:
            return False
        left, right = _casteljau(bc)
        stack += [(left, lev + 1), (right, lev + 1)]
    return True


def _pd_on(M: PMat, lo: Fraction, hi: Fraction) -> bool:
    if len(M) == 1:
        return _poly_positive(M[0][0], lo, hi)
    det = _add(_mul(M[0][0], M[1][1]), _scale(_mul(M[0][1], M[1][0]), Fraction(-1)))
    return _poly_positive(M[0][0], lo, hi) and _poly_positive(det, lo, hi)


def piece_matrices(fam: Family, pc: Piece) -> tuple[PMat, PMat, bool]:
    """Exact ``Q(sigma)`` and normalised ``M(sigma)`` of one piece; the flag says whether
    the structural zero constant term (Version 3, first piece) holds exactly."""
    g = fam.gains
    c = Fraction(float(pc.c))
    b = pc.coef.shape[1]
    T = len(pc.coef)
    Q: PMat = [[[_q(0.5 * (pc.coef[t][i, j] + pc.coef[t][j, i])) for t in range(T)]
                for j in range(b)] for i in range(b)]
    r = fam.r
    KO, Kp = Fraction(float(g.K_Omega)), Fraction(float(g.K_phi))
    zero_ok = True
    if fam.version == 3 and pc.quadratic:
        q0 = _q(pc.coef[0][0, 0])
        Q[0][0][0], Q[1][1][0] = q0, q0 * KO / r**2
        Q[0][1][0] = Q[1][0][0] = Fraction(0)
    if fam.version in (1, 2):
        fac: Poly = [2 * (Kp - c)] if pc.quadratic else [-2 * c, Fraction(0), 2 * Kp]
        return Q, _mscale(Q, fac), zero_ok
    Ah: PMat = [[[Fraction(0)], [KO / r]], [[-r], [Fraction(0), -Kp]]]
    H = _madd(_mmul(_T(Ah), Q), _mmul(Q, Ah))
    if pc.quadratic:  # M = -(H + 2 c sigma Q), then divide by sigma
        M = _mscale(_madd(H, _mscale(Q, [Fraction(0), 2 * c])), Fraction(-1))
        zero_ok = all(e[0] == 0 for row in M for e in row)
        M = [[e[1:] or [Fraction(0)] for e in row] for row in M]
    else:  # M = -(sigma H + 2 c Q)
        M = _mscale(_madd(_mscale(H, [Fraction(0), Fraction(1)]), _mscale(Q, 2 * c)),
                    Fraction(-1))
    return Q, M, zero_ok


def prove_family(fam: Family) -> dict[str, object]:
    """Exact verification of every piece; ``ok`` is the conjunction of everything."""
    pieces = []
    ok = True
    prev_hi: Fraction | None = None
    for pc in fam.pieces:
        lo, hi = Fraction(float(pc.lo)), Fraction(float(pc.hi))
        Q, M, zero_ok = piece_matrices(fam, pc)
        q_pd, m_pd = _pd_on(Q, lo, hi), _pd_on(M, lo, hi)
        contiguous = (prev_hi is None and lo == 0) or prev_hi == lo
        prev_hi = hi
        pieces.append({"interval": [str(lo), str(hi)], "Q_pd": q_pd, "M_pd": m_pd,
                       "structural_zero": zero_ok, "contiguous": bool(contiguous)})
        ok &= q_pd and m_pd and zero_ok and bool(contiguous)
    covers = prev_hi is not None and prev_hi**2 > 2
    return {"pieces": pieces, "covers_sqrt2": bool(covers), "ok": bool(ok and covers)}
