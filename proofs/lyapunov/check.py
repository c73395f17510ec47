"""Solver-independent checks of Lyapunov certificates.

* :func:`check_dense` - numpy eigenvalues on the invariant subspace ``1'e = 0``, with a
  basis built here from scratch (a null space of the ``1'`` rows, not the Fourier basis
  the solver used): ``lambda_min(V'PV) > 0`` and ``lambda_max(V'(A'P + PA + 2 alpha P)V)
  <= 0``. Both are basis independent (Sylvester's law of inertia).
* :func:`check_blocks` - the same per frequency block, plus a check that the blocks are
  those of the ring (their eigenvalues against an FFT of the circulant rows).
* :func:`check_exact` - exact rational arithmetic (``fractions``) after rounding ``P``:
  positive definiteness of ``V'PV`` and ``-V'(A'P + PA + 2 alpha P)V`` by exact
  elimination, with the rational basis ``V = [e_i - e_n]`` of ``1-perp``.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from scipy.linalg import null_space

from proofs.lyapunov import ring


def own_basis(version: int, n: int) -> np.ndarray:
    """Orthonormal basis of ``{e : 1'e = 0}`` (per block for Version 3) via ``null_space``."""
    ones = np.ones((1, n))
    if version == 3:
        ones = np.block([[ones, np.zeros((1, n))], [np.zeros((1, n)), ones]])
    return null_space(ones)


def check_dense(A: np.ndarray, P: np.ndarray, alpha: float, version: int, n: int
                ) -> dict[str, float | bool]:
    """Eigenvalue check of ``P > 0`` and ``A'P + PA + 2 alpha P <= 0`` on ``1'e = 0``.

    Returns ``p_min``, ``lmi_max``, ``lmi_max_rel`` (divided by ``||A||_F ||P||_F`` on the
    subspace), ``invariant`` (residual of ``A V = V (V'AV)``) and ``ok``.
    """
    V = own_basis(version, n)
    if V.shape[1] == 0:
        return {"p_min": float("inf"), "lmi_max": -float("inf"), "lmi_max_rel": -1.0,
                "invariant": 0.0, "ok": True}
    Ps = V.T @ P @ V
    Ps = 0.5 * (Ps + Ps.T)
    As = V.T @ A @ V
    L = As.T @ Ps + Ps @ As + 2 * alpha * Ps
    L = 0.5 * (L + L.T)
    p_min = float(np.linalg.eigvalsh(Ps)[0])
    l_max = float(np.linalg.eigvalsh(L)[-1])
    scale = float(np.linalg.norm(As) * np.linalg.norm(Ps))  # Frobenius: cheap at scale
    inv = float(np.max(np.abs(A @ V - V @ As))) if V.size else 0.0
    return {"p_min": p_min, "lmi_max": l_max, "lmi_max_rel": l_max / scale,
            "invariant": inv, "ok": bool(p_min > 0 and l_max <= 0 and inv < 1e-9)}


def ring_mode_eigs(version: int, n: int, gains: ring.Gains) -> np.ndarray:
    """Eigenvalues of ``A`` per frequency ``k = 1 .. n//2`` from an FFT of the circulant
    first rows (independent of :func:`ring.mode_blocks`); shape ``(n//2, 2)``."""
    c_row = ring.circulant_C(n)[0] if n <= 4096 else _row(n, 0.5, 0.5)
    d_row = ring.circulant_D(n)[0] if n <= 4096 else _row(n, 0.5, -0.5)
    # eigenvalue of a circulant with first row r on exp(i theta_k j): sum_j r_j w^{jk}
    lam_c = np.fft.ifft(c_row) * n
    lam_d = np.fft.ifft(d_row) * n
    k = ring.frequencies(n)
    mu = lam_c[k].real - 1.0
    if version == 1:
        ev = gains.K_phi * mu + 0j
        return np.stack([ev, ev], -1)
    if version == 2:
        ev = gains.K_phi * mu + gains.f * lam_d[k]
        return np.stack([ev, np.conj(ev)], -1)
    disc = np.sqrt((gains.K_phi * mu) ** 2 + 4 * gains.K_Omega * mu + 0j)
    return np.stack([(gains.K_phi * mu + disc) / 2, (gains.K_phi * mu - disc) / 2], -1)


def _row(n: int, right: float, left: float) -> np.ndarray:
    r = np.zeros(n)
    r[1 % n] += right
    r[(n - 1) % n] += left
    return r


def check_blocks(A_blocks: np.ndarray, P_blocks: np.ndarray, alpha: float, version: int,
                 n: int, gains: ring.Gains) -> dict[str, float | bool]:
    """Per-block eigenvalue check of a reduced / all-n certificate.

    ``lmi_max_rel`` is the worst ``lambda_max(L_k) / (||A_k|| ||P_k||)`` over blocks, and
    ``blocks_vs_fft`` the largest distance between the blocks'
    characteristic polynomials (trace, determinant) and those of the FFT spectrum of the
    ring (:func:`ring_mode_eigs`), relative to ``||A||``.
    """
    from proofs.lyapunov.sdp import block_margins

    if len(A_blocks) == 0:  # n = 1: nothing to certify
        return {"p_min_rel": 1.0, "lmi_max_rel": -1.0, "blocks_vs_fft": 0.0, "ok": True}
    pmin, lmax = block_margins(A_blocks, P_blocks, alpha)
    nA = np.linalg.norm(A_blocks, ord=2, axis=(1, 2))
    nP = np.linalg.norm(P_blocks, ord=2, axis=(1, 2))
    ref = ring_mode_eigs(version, n, gains)
    if A_blocks.shape[1] == 1:
        tr_ref, det_ref = ref[:, 0].real, ref[:, 0].real
        tr, det = A_blocks[:, 0, 0], A_blocks[:, 0, 0]
    else:  # compare characteristic polynomials (eigenvalues are ill-posed near defects)
        tr_ref, det_ref = (ref[:, 0] + ref[:, 1]).real, (ref[:, 0] * ref[:, 1]).real
        tr = A_blocks[:, 0, 0] + A_blocks[:, 1, 1]
        det = A_blocks[:, 0, 0] * A_blocks[:, 1, 1] - A_blocks[:, 0, 1] * A_blocks[:, 1, 0]
    sA = float(np.max(nA)) or 1.0  # errors relative to ||A||
    err = float(max(np.max(np.abs(tr - tr_ref)) / sA,
                    np.max(np.abs(det - det_ref)) / sA**2))
    rel = lmax / (nA * nP)
    return {"p_min_rel": float(np.min(pmin / nP)), "lmi_max_rel": float(np.max(rel)),
            "blocks_vs_fft": err,
            "ok": bool(np.all(pmin > 0) and np.all(lmax <= 0) and err < 1e-9)}


def _is_pd(M: list[list[Fraction]]) -> tuple[bool, Fraction]:
    """Exact positive definiteness by symmetric Gaussian elimination; returns
    ``(pd, smallest pivot)``."""
    M = [row[:] for row in M]
    d = len(M)
    piv_min: Fraction | None = None
    for i in range(d):
        p = M[i][i]
        piv_min = p if piv_min is None or p < piv_min else piv_min
        if p <= 0:
            return False, p
        for r in range(i + 1, d):
            f = M[r][i] / p
            if f:
                for c in range(i, d):
                    M[r][c] -= f * M[i][c]
    return True, piv_min if piv_min is not None else Fraction(1)


def check_exact(A: np.ndarray, P: np.ndarray, alpha: float, version: int, n: int, *,
                max_den: int = 10**9) -> dict[str, object]:
    """Exact check in rationals: ``A`` and ``alpha`` taken as the exact binary fractions of
    their floats, ``P`` rounded to denominators ``<= max_den`` and symmetrised; then
    ``V'PV > 0`` and ``-V'(A'P + PA + 2 alpha P)V > 0`` with ``V = [e_i - e_n]``."""
    d = A.shape[0]
    Af = [[Fraction(float(x)) for x in row] for row in A]
    Pf = [[Fraction(float(P[i, j] + P[j, i]) / 2).limit_denominator(max_den)
           for j in range(d)] for i in range(d)]
    al = Fraction(float(alpha))
    blocks = [list(range(n))] if version != 3 else [list(range(n)), list(range(n, 2 * n))]
    cols = []  # rational basis of 1-perp: e_i - e_last within each block
    for blk in blocks:
        for i in blk[:-1]:
            cols.append((i, blk[-1]))

    def congruence(M: list[list[Fraction]]) -> list[list[Fraction]]:
        return [[M[a][c] - M[a][dd] - M[b][c] + M[b][dd] for (c, dd) in cols]
                for (a, b) in cols]

    AtP = [[sum(Af[k][i] * Pf[k][j] for k in range(d)) for j in range(d)] for i in range(d)]
    L = [[-(AtP[i][j] + AtP[j][i] + 2 * al * Pf[i][j]) for j in range(d)] for i in range(d)]
    p_ok, p_piv = _is_pd(congruence(Pf))
    l_ok, l_piv = _is_pd(congruence(L))
    return {"P_pd": p_ok, "lmi_pd": l_ok, "P_min_pivot": float(p_piv),
            "lmi_min_pivot": float(l_piv), "max_den": max_den, "ok": p_ok and l_ok}
