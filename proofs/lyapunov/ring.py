"""The ring: circulant matrices, real Fourier basis and the Appendix error dynamics.

Everything here is derived from the paper's Appendix and Eqs. (3)-(6), independently of
``encircle_core``.

Conventions
-----------
* ``C`` is the circulant with first row ``(0 1/2 0 ... 0 1/2)``: ``(C phi)_i`` is the mean of
  the neighbours' phases (Appendix, ``phi_bar = C phi + b``).
* ``D`` is the matrix for which ``Delta = D phi + g`` with ``Delta_i = (phi_{i+1} -
  phi_{i-1})/2`` (Eq. (4) and the Appendix formulas for ``Delta_1``, ``Delta_n``). Its first
  row is ``(0 1/2 0 ... 0 -1/2)``: the paper prints ``(0 -1/2 0 ... 0 1/2)``, which is
  ``-D`` and contradicts its own ``Delta_1``. Every decay rate below is the same for both
  signs (``D`` is skew and commutes with ``C``), only ``A`` of Version 2 differs.
* For ``n = 2`` entries that land on the same column add (``C = [[0,1],[1,0]]``, ``D = 0``);
  for ``n = 1``, ``C = [[1]]`` and the invariant subspace ``1'e = 0`` is ``{0}``.
* Mode ``k`` (``theta_k = 2 pi k / n``): ``C - I`` has eigenvalue ``-m_k`` with
  ``m_k = 1 - cos theta_k``; ``D`` has ``+i sin theta_k`` on ``exp(i theta_k j)``.
  The all-n certificates use the mode parameter ``sigma_k = sqrt(m_k) in (0, sqrt 2]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

VERSIONS = (1, 2, 3)


@dataclass(frozen=True)
class Gains:
    """Planner gains: ``K_phi`` (Eqs. (3)-(6)), ``Omega`` (Eq. (3)), ``s`` (escape window,
    Eq. (4), ``f = 1/s``) and ``K_Omega`` (Eq. (5))."""

    K_phi: float = 1.0
    Omega: float = 0.06
    s: float = 10.0
    K_Omega: float = 0.25

    @property
    def f(self) -> float:
        """``f = 1/s`` (proof of Proposition 2)."""
        return 1.0 / self.s

    def as_dict(self) -> dict[str, float]:
        return {"K_phi": self.K_phi, "Omega": self.Omega, "s": self.s,
                "K_Omega": self.K_Omega}


def circulant_C(n: int) -> np.ndarray:
    """``C``: circulant with first row ``(0 1/2 0 ... 0 1/2)`` (Appendix)."""
    C = np.zeros((n, n))
    for j in range(n):
        C[j, (j + 1) % n] += 0.5
        C[j, (j - 1) % n] += 0.5
    return C


def circulant_D(n: int) -> np.ndarray:
    """``D`` with ``Delta = D phi + g``, ``Delta_i = (phi_{i+1} - phi_{i-1})/2`` (Eq. (4))."""
    D = np.zeros((n, n))
    for j in range(n):
        D[j, (j + 1) % n] += 0.5
        D[j, (j - 1) % n] -= 0.5
    return D


def frequencies(n: int) -> np.ndarray:
    """Distinct nonzero frequency indices ``k = 1 .. floor(n/2)``."""
    return np.arange(1, n // 2 + 1)


def mode_m(n: int, k: np.ndarray | int) -> np.ndarray:
    """``m_k = 1 - cos(2 pi k / n)``: minus the eigenvalue of ``C - I`` (footnote 3)."""
    k = np.asarray(k, dtype=float)
    return 2.0 * np.sin(np.pi * k / n) ** 2  # = 1 - cos(2 pi k/n), accurate for small k/n


def mode_sin(n: int, k: np.ndarray | int) -> np.ndarray:
    """``sin(2 pi k / n)``: ``D`` acts as ``i sin theta_k`` on mode ``k``."""
    return np.sin(2.0 * np.pi * np.asarray(k, dtype=float) / n)


def real_fourier_basis(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal real Fourier basis of ``1-perp``.

    Returns
    -------
    U
        ``n x (n-1)``: columns ``c_1, s_1, c_2, s_2, ...`` (``sqrt(2/n) cos / sin(theta_k j)``)
        and, for even ``n``, the alternating vector ``(-1)^j / sqrt(n)`` last.
    k_of_col
        Frequency index of each column.
    is_sin
        True for the ``s_k`` columns.
    """
    j = np.arange(n)
    cols, ks, sins = [], [], []
    for k in range(1, (n - 1) // 2 + 1):
        th = 2.0 * np.pi * k * j / n
        cols += [np.sqrt(2.0 / n) * np.cos(th), np.sqrt(2.0 / n) * np.sin(th)]
        ks += [k, k]
        sins += [False, True]
    if n % 2 == 0 and n >= 2:
        cols.append((-1.0) ** j / np.sqrt(n))
        ks.append(n // 2)
        sins.append(False)
    U = np.array(cols).T if cols else np.zeros((n, 0))
    return U, np.array(ks, dtype=int), np.array(sins, dtype=bool)


def subspace_basis(version: int, n: int) -> np.ndarray:
    """Orthonormal basis of the invariant subspace ``1'e = 0`` of the error state.

    For Version 3 the state is ``(e_Omega, e_phi)`` and both blocks satisfy ``1'e = 0``
    (``1' e_Omega(0) = 0`` because ``Omega^r(0) = 0``, Eq. (5)).
    """
    U, _, _ = real_fourier_basis(n)
    if version == 3:
        Z = np.zeros_like(U)
        return np.block([[U, Z], [Z, U]])
    return U


def error_dynamics(version: int, n: int, gains: Gains) -> np.ndarray:
    """Matrix ``A`` of the Appendix error dynamics ``e' = A e``.

    Version 1 (proof of Prop. 1): ``A = K_phi (C - I)``.
    Version 2 (proof of Prop. 2): ``A = K_phi (C - I) + f D``, ``f = 1/s``.
    Version 3 (from Eqs. (5)-(6)): with ``e_phi = (C - I) phi + b`` and
    ``e_Omega = Omega^r + xi - xi_bar 1``, ``e_Omega' = K_Omega e_phi`` and
    ``e_phi' = (C - I)(Omega^r + xi) + K_phi (C - I) e_phi = (C - I) e_Omega
    + K_phi (C - I) e_phi``, so for the stacked state ``(e_Omega, e_phi)``
    ``A = [[0, K_Omega I], [C - I, K_phi (C - I)]]`` (the paper labels the state
    ``(e_phi, e_Omega)`` but its matrix acts on ``(e_Omega, e_phi)``).
    """
    L = circulant_C(n) - np.eye(n)
    if version == 1:
        return gains.K_phi * L
    if version == 2:
        return gains.K_phi * L + gains.f * circulant_D(n)
    if version == 3:
        return np.block([[np.zeros((n, n)), gains.K_Omega * np.eye(n)],
                         [L, gains.K_phi * L]])
    raise ValueError(f"version must be 1, 2 or 3, not {version!r}")


def v3_mode_rate(m: np.ndarray, gains: Gains) -> np.ndarray:
    """Decay rate of the Version 3 mode with ``C - I -> -m``: by the Lemma the eigenvalues
    solve ``lambda^2 + K_phi m lambda + K_Omega m = 0``; returns ``-max Re lambda``."""
    m = np.asarray(m, dtype=float)
    disc = (gains.K_phi * m) ** 2 - 4.0 * gains.K_Omega * m
    root = np.sqrt(np.maximum(disc, 0.0))
    return 0.5 * (gains.K_phi * m - root)


def mode_rates(version: int, n: int, gains: Gains) -> np.ndarray:
    """Exact decay rate of each frequency ``k = 1 .. floor(n/2)`` (closed form)."""
    m = mode_m(n, frequencies(n))
    if version in (1, 2):  # D is skew and commutes with C: only the real part K_phi m counts
        return gains.K_phi * m
    return v3_mode_rate(m, gains)


def exact_rate(version: int, n: int, gains: Gains) -> float:
    """Exact spectral decay rate on ``1'e = 0``: ``-max Re lambda(A|_{1-perp})``
    (``inf`` for ``n = 1``, where the subspace is ``{0}``)."""
    if n < 2:
        return float("inf")
    return float(np.min(mode_rates(version, n, gains)))


def mode_blocks(version: int, n: int, gains: Gains) -> np.ndarray:
    """Per-frequency blocks of ``A`` in the real Fourier basis, shape ``(n//2, b, b)``.

    Version 1: ``b = 1``, ``[-K_phi m_k]`` (same on ``c_k`` and ``s_k``).
    Version 2: ``b = 2`` on ``(c_k, s_k)``: ``[[-K_phi m, f sin], [-f sin, -K_phi m]]``
    (for ``k = n/2`` only the ``c`` part exists and ``sin = 0``).
    Version 3: ``b = 2`` on ``(e_Omega, e_phi)`` along each real vector:
    ``[[0, K_Omega], [-m, -K_phi m]]`` (the Lemma with ``B = C - I``); ``c_k`` and ``s_k``
    get the same block, so the 4 x 4 block of the pair is this one twice.
    """
    k = frequencies(n)
    m = mode_m(n, k)
    N = len(k)
    if version == 1:
        return (-gains.K_phi * m).reshape(N, 1, 1)
    out = np.zeros((N, 2, 2))
    if version == 2:
        sn = mode_sin(n, k)
        sn[2 * k == n] = 0.0
        out[:, 0, 0] = out[:, 1, 1] = -gains.K_phi * m
        out[:, 0, 1] = gains.f * sn
        out[:, 1, 0] = -gains.f * sn
        return out
    out[:, 0, 1] = gains.K_Omega
    out[:, 1, 0] = -m
    out[:, 1, 1] = -gains.K_phi * m
    return out


def assemble(version: int, n: int, blocks: np.ndarray, *, fill: float = 1.0) -> np.ndarray:
    """Assemble a full-space symmetric matrix from per-frequency blocks (inverse of
    :func:`mode_blocks` for ``A``); the ``1`` direction(s) get ``fill`` so that an
    assembled ``P`` is positive definite on the whole space."""
    U, kcol, is_sin = real_fourier_basis(n)
    idx = kcol - 1
    if version == 1:
        vals = blocks[idx, 0, 0]
        return (U * vals) @ U.T + fill * np.ones((n, n)) / n
    if version == 2:
        S = np.zeros((n - 1, n - 1)) if n > 1 else np.zeros((0, 0))
        c = 0
        while c < len(kcol):
            kk = kcol[c] - 1
            if c + 1 < len(kcol) and is_sin[c + 1]:
                S[c:c + 2, c:c + 2] = blocks[kk]
                c += 2
            else:
                S[c, c] = blocks[kk, 0, 0]
                c += 1
        return U @ S @ U.T + fill * np.ones((n, n)) / n
    W = subspace_basis(3, n)
    d = len(kcol)
    S = np.zeros((2 * d, 2 * d))
    ar = np.arange(d)
    S[ar, ar] = blocks[idx, 0, 0]
    S[ar, d + ar] = S[d + ar, ar] = blocks[idx, 0, 1]
    S[d + ar, d + ar] = blocks[idx, 1, 1]
    one = np.ones((n, n)) / n
    Z = np.zeros((n, n))
    return W @ S @ W.T + fill * np.block([[one, Z], [Z, one]])
