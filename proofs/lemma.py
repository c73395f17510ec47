"""The Lemma of the Appendix and the Version 3 error dynamics (Prop. 3).

Lemma: ``A = [[0, k1 I], [B, k2 B]]``; for ``B u = mu u`` the roots ``lambda`` of
``lambda^2 - k2 mu lambda - k1 mu`` are eigenvalues of A with eigenvectors ``(k1 u, lambda u)``.
Stronger (checked too): ``det(lambda I - A) = det(lambda^2 I - (k1 + k2 lambda) B)``, so these
are *all* the eigenvalues, with multiplicity.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from proofs import circulant as circ

k1, k2, mu, lam = sp.symbols("k1 k2 mu lambda")


def lemma_symbolic() -> dict[str, str]:
    """Proof on span{u}: A acts on ``(a u, c u)`` as the 2x2 matrix ``[[0, k1], [mu, k2 mu]]``.

    The residual ``A (k1, lam) - lam (k1, lam)`` is reduced modulo the quadratic; both
    components vanish. The general ``n`` enters only through ``B u = mu u``.
    """
    M = sp.Matrix([[0, k1], [mu, k2 * mu]])
    vec = sp.Matrix([k1, lam])
    quad = lam**2 - k2 * mu * lam - k1 * mu
    res = M * vec - lam * vec
    red = [sp.rem(sp.expand(r), quad, lam) for r in res]
    charp = sp.factor((lam * sp.eye(2) - M).det())
    return {"residual_mod_quadratic": str(red), "char_poly_2x2": str(charp),
            "eigvec_nonzero": "first component k1 != 0 (hypothesis k1 != 0)"}


def block(Bm: sp.Matrix, a: sp.Expr, c: sp.Expr) -> sp.Matrix:
    """``[[0, a I], [B, c B]]``."""
    n = Bm.shape[0]
    return sp.Matrix(sp.BlockMatrix([[sp.zeros(n), a * sp.eye(n)], [Bm, c * Bm]]))


def charpoly_identity(Bm: sp.Matrix, a: sp.Expr, c: sp.Expr) -> bool:
    """Exact ``det(lam I - A) == det(lam^2 I - (a + c lam) B)`` (polynomial identity in lam)."""
    n = Bm.shape[0]
    lhs = block(Bm, a, c).charpoly(lam).as_expr()
    rhs = (lam**2 * sp.eye(n) - (a + c * lam) * Bm).det(method="berkowitz")
    return sp.expand(lhs - rhs) == 0


def lemma_numeric(rng: np.random.Generator, n: int) -> float:
    """Max residual ``|A w - lambda w|/|w|`` over all ``(mu, u)`` of a random complex B."""
    Bm = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
    a, c = rng.uniform(0.2, 3.0, 2)
    A = np.block([[np.zeros((n, n)), a * np.eye(n)], [Bm, c * Bm]])
    mus, U = np.linalg.eig(Bm)
    worst = 0.0
    for m_, u in zip(mus, U.T, strict=True):
        for r in np.roots([1.0, -c * m_, -a * m_]):
            w = np.concatenate([a * u, r * u])
            worst = max(worst, float(np.linalg.norm(A @ w - r * w) / np.linalg.norm(w)))
    return worst


def v3_error_rates(n: int) -> dict[str, sp.Matrix]:
    """Derive ``(e_Omega', e_phi')`` of Version 3 symbolically for one n (Eqs. (5)-(6)).

    ``e_phi = (C - I) phi + b``, ``e_Omega = Omega + xi - mean(xi) 1`` with ``xi`` constant.
    Returns the derived rates and ``A_tilde (e_Omega; e_phi)`` as printed, and the same matrix
    applied in the order the Appendix *states*, ``e = (e_phi; e_Omega)``.
    """
    phi = sp.Matrix(sp.symbols(f"phi1:{n + 1}", real=True))
    Om = sp.Matrix(sp.symbols(f"Omega1:{n + 1}", real=True))
    xi = sp.Matrix(sp.symbols(f"xi1:{n + 1}", real=True))
    KO, Kp = circ.KOm, circ.Kphi
    L = circ.C(n) - sp.eye(n)
    e_phi = L * phi + circ.b(n)
    xbar = sum(xi) / n
    e_Om = Om + xi - xbar * sp.ones(n, 1)
    dOm = KO * e_phi
    dphi = Om + Kp * e_phi + xi
    de_phi = L * dphi
    de_Om = dOm
    At = block(L, KO, Kp)
    stacked_printed = At * sp.Matrix.vstack(e_Om, e_phi)
    stacked_stated = At * sp.Matrix.vstack(e_phi, e_Om)
    derived = sp.Matrix.vstack(de_Om, de_phi)
    return {"derived": derived, "A_on_(eOm,ephi)": stacked_printed,
            "A_on_(ephi,eOm)": stacked_stated,
            "derived_in_stated_order": sp.Matrix.vstack(de_phi, de_Om)}
