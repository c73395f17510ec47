"""Circulant matrices of the Appendix and their spectra (Props. 1-3).

Conventions. A circulant matrix is given by its *first row* ``c``:
``M[i, j] = c[(j - i) mod n]``. With the up-shift ``P`` (``(P x)_i = x_{i+1}``, indices
mod n), ``M = sum_k c_k P^k``. The DFT vectors ``v_m = (w^{m k})_{k=0..n-1}``,
``w = exp(2 pi i / n)``, are eigenvectors of every circulant: ``M v_m = (sum_k c_k w^{mk}) v_m``.

Entries that land on the same column (``n = 2``: successor = predecessor; ``n = 1``: both are
the robot itself) are *added*, which is what the neighbour formulas of the Appendix require.
The paper's ``D`` (first row ``(0, -1/2, 0, ..., 0, 1/2)``) is kept as :func:`D_printed`; the
matrix that actually gives ``Delta = D phi + g`` is :func:`D` (first row ``(0, 1/2, ..., -1/2)``).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

Number = int | sp.Rational


def _circulant_from_taps(n: int, taps: dict[int, sp.Expr]) -> sp.Matrix:
    """Circulant with ``sum_k taps[k] P^k``; coinciding taps (mod n) are added."""
    row = [sp.Integer(0)] * n
    for k, c in taps.items():
        row[k % n] += c
    return sp.Matrix(n, n, lambda i, j: row[(j - i) % n])


def C(n: int) -> sp.Matrix:
    """Appendix ``C``: first row ``(0, 1/2, 0, ..., 0, 1/2)``; ``(C phi)_i`` = neighbour mean."""
    half = sp.Rational(1, 2)
    return _circulant_from_taps(n, {1: half, -1: half})


def D(n: int) -> sp.Matrix:
    """``D`` with ``(D phi)_i = (phi_{i+1} - phi_{i-1})/2``: first row ``(0, 1/2, ..., -1/2)``."""
    half = sp.Rational(1, 2)
    return _circulant_from_taps(n, {1: half, -1: -half})


def D_printed(n: int) -> sp.Matrix:
    """``D`` exactly as printed in the Appendix: first row ``(0, -1/2, 0, ..., 0, 1/2)``."""
    return -D(n)


def C_literal(n: int) -> sp.Matrix:
    """``C`` read literally as the row ``(0, 1/2, 0..0, 1/2)`` of length n, overwriting, not adding.

    For ``n = 2`` the row ``(0, 1/2)`` has a single 1/2; for ``n = 1`` it is ``(0)``.
    """
    row = [sp.Integer(0)] * n
    if n >= 2:
        row[1] = sp.Rational(1, 2)
        row[n - 1] = sp.Rational(1, 2)
    return sp.Matrix(n, n, lambda i, j: row[(j - i) % n])


def b(n: int) -> sp.Matrix:
    """Appendix ``b = (-pi, 0, ..., 0, pi)^T`` (coinciding entries added: ``n = 1`` gives 0)."""
    v = [sp.Integer(0)] * n
    v[0] += -sp.pi
    v[n - 1] += sp.pi
    return sp.Matrix(v)


def g(n: int) -> sp.Matrix:
    """Appendix ``g = (pi, 0, ..., 0, pi)^T`` (``n = 1`` gives ``2 pi``)."""
    v = [sp.Integer(0)] * n
    v[0] += sp.pi
    v[n - 1] += sp.pi
    return sp.Matrix(v)


def neighbour_formulas(phi: list[sp.Expr]) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """Ground truth ``bar phi_i`` and ``Delta_i`` from the wrap rule of the Appendix.

    The predecessor of robot 1 is robot n at phase ``phi_n - 2 pi``; the successor of robot n
    is robot 1 at ``phi_1 + 2 pi``. Valid for every ``n >= 1``.
    """
    n = len(phi)
    bar, delta = [], []
    for i in range(n):
        succ = phi[(i + 1) % n] + (2 * sp.pi if i == n - 1 else 0)
        pred = phi[(i - 1) % n] - (2 * sp.pi if i == 0 else 0)
        bar.append((succ + pred) / 2)
        delta.append((succ - pred) / 2)
    return bar, delta


# ----------------------------------------------------------------------------- closed forms
m_sym, n_sym, k_sym = sp.symbols("m n k", integer=True)
Kphi, KOm, f_sym = sp.symbols("K_phi K_Omega f", positive=True)


def eig_C_minus_I(m: sp.Expr = m_sym, n: sp.Expr = n_sym) -> sp.Expr:
    """Eigenvalue ``cos(2 pi m / n) - 1`` of ``C - I`` on the DFT vector ``v_m``."""
    return sp.cos(2 * sp.pi * m / n) - 1


def eig_D(m: sp.Expr = m_sym, n: sp.Expr = n_sym) -> sp.Expr:
    """Eigenvalue ``i sin(2 pi m / n)`` of :func:`D` on ``v_m`` (``-i sin`` for the printed D)."""
    return sp.I * sp.sin(2 * sp.pi * m / n)


def eig_prop1(m: sp.Expr = m_sym, n: sp.Expr = n_sym) -> sp.Expr:
    """Eigenvalue of ``K_phi (C - I)`` (Prop. 1): ``K_phi (cos(2 pi m/n) - 1)``."""
    return Kphi * eig_C_minus_I(m, n)


def eig_prop2(m: sp.Expr = m_sym, n: sp.Expr = n_sym) -> sp.Expr:
    """Eigenvalue of ``K_phi (C - I) + f D`` (Prop. 2): ``K_phi (cos - 1) + i f sin``."""
    return Kphi * eig_C_minus_I(m, n) + f_sym * eig_D(m, n)


def eig_prop3(m: sp.Expr = m_sym, n: sp.Expr = n_sym) -> tuple[sp.Expr, sp.Expr]:
    """The two eigenvalues of the Version 3 block matrix for mode m (roots of the Lemma)."""
    mu = eig_C_minus_I(m, n)
    disc = Kphi**2 * mu**2 + 4 * KOm * mu
    return ((Kphi * mu + sp.sqrt(disc)) / 2, (Kphi * mu - sp.sqrt(disc)) / 2)


def prove_dft_general_n() -> dict[str, str]:
    """Symbolic proof, for general n, m, k, that ``v_m`` is an eigenvector of ``C`` and ``D``.

    Row k of ``M v_m`` is ``(v_{k+1} +- v_{k-1})/2``; with ``w^n = 1`` the wrap-around rows
    need no special case. The residual ``(M v_m)_k - lambda_m (v_m)_k`` simplifies to 0.
    Returns the residuals as strings (all ``"0"`` when the proof goes through).
    """
    w = sp.exp(2 * sp.pi * sp.I / n_sym)
    vk = w ** (m_sym * k_sym)
    shift = {+1: w ** (m_sym * (k_sym + 1)), -1: w ** (m_sym * (k_sym - 1))}
    res_c = (shift[1] + shift[-1]) / 2 - (eig_C_minus_I() + 1) * vk
    res_d = (shift[1] - shift[-1]) / 2 - eig_D() * vk
    # wrap rows: v_{k+n} = v_k because w^{m n} = exp(2 pi i m) = 1 for integer m
    wrap = w ** (m_sym * (k_sym + n_sym)) - vk
    out = {}
    for name, expr in (("C", res_c), ("D", res_d), ("wrap", wrap)):
        out[name] = str(sp.simplify(sp.expand_complex(sp.expand(sp.powsimp(expr)))))
    return out


def cyclotomic_check(n: int) -> dict[str, bool]:
    """Exact check in ``Q(w)``, ``w`` a primitive n-th root: ``M v_m = lambda_m v_m`` for all m.

    ``w`` is a polynomial variable reduced modulo the cyclotomic polynomial ``Phi_n``, so no
    floating point is involved. Checks ``C - I``, ``D`` and ``D_printed`` (sign), plus the
    Chebyshev identity ``det(x I - C) = 2^{1-n} (T_n(x) - 1)`` for the real spectrum.
    """
    w, x = sp.symbols("w x")
    phi_n = sp.Poly(sp.cyclotomic_poly(n, w), w, domain="QQ")

    ok = {"C-I": True, "D": True, "D_printed_is_minus": True}
    mats = {"C-I": C(n) - sp.eye(n), "D": D(n), "D_printed_is_minus": D_printed(n)}
    for m in range(n):
        v = [sp.Poly(w ** ((m * k) % n), w, domain="QQ") for k in range(n)]
        wm, wmi = sp.Poly(w ** (m % n), w, domain="QQ"), sp.Poly(w ** ((-m) % n), w, domain="QQ")
        lam = {"C-I": (wm + wmi) * sp.Rational(1, 2) - 1, "D": (wm - wmi) * sp.Rational(1, 2)}
        lam["D_printed_is_minus"] = -lam["D"]
        for key, M in mats.items():
            for i in range(n):
                row = sum((v[j] * M[i, j] for j in range(n) if M[i, j] != 0),
                          sp.Poly(0, w, domain="QQ"))
                if not (row - lam[key] * v[i]).rem(phi_n).is_zero:
                    ok[key] = False
    CI = mats["C-I"]
    cheb = sp.expand(C(n).charpoly(x).as_expr()
                     - sp.Rational(1, 2 ** (n - 1)) * (sp.chebyshevt(n, x) - 1))
    ok["charpoly_C_chebyshev"] = cheb == 0
    ok["rank_C-I_is_n-1"] = CI.rank() == n - 1
    return ok


def fft_check(n: int, rng: np.random.Generator, kphi: float = 1.3,
              f: float = 0.7) -> dict[str, float]:
    """Numeric check at scale: the closed forms against ``fft`` of the circulant's first column.

    For a circulant with first row ``c``, ``M x = ifft(fft(col) * fft(x))`` with ``col`` its first
    column, so the eigenvalues are ``fft(col)`` in DFT order. Also applies ``M`` to a random
    vector by rolling (independent of the FFT) and compares with the spectral product.
    """
    m = np.arange(n)
    col = np.zeros(n, dtype=complex)  # first column of K(C-I) + f D
    col[0] += -kphi
    col[(-1) % n] += kphi / 2 + f / 2  # M[n-1, 0] = c[(0 - (n-1)) mod n] = c[1]
    col[1 % n] += kphi / 2 - f / 2  # M[1, 0] = c[n-1]
    lam_fft = np.fft.fft(col)
    lam_closed = kphi * (np.cos(2 * np.pi * m / n) - 1) + 1j * f * np.sin(2 * np.pi * m / n)
    # FFT ordering uses exp(-2 pi i m k/n) on the column = exp(+...) on the row: same m
    x = rng.standard_normal(n)
    mx_roll = -kphi * x + (kphi / 2 + f / 2) * np.roll(x, -1) + (kphi / 2 - f / 2) * np.roll(x, 1)
    mx_spec = np.fft.ifft(lam_closed * np.fft.fft(x)).real
    return {
        "n": n,
        "max_abs_eig_error": float(np.max(np.abs(lam_fft - lam_closed))),
        "max_abs_apply_error": float(np.max(np.abs(mx_roll - mx_spec))),
        "max_real_part_nonzero_modes": float(np.max(lam_closed.real[1:])) if n > 1 else 0.0,
    }


def min_eig_C_minus_I(n: int) -> float:
    """Smallest eigenvalue of ``C - I``: ``cos(2 pi floor(n/2)/n) - 1`` (-2 only for even n)."""
    return float(np.cos(2 * np.pi * (n // 2) / n) - 1)
