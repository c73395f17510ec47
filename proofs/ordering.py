"""Phase ordering along whole trajectories (closing remark of the Appendix).

Gap dynamics. With the up-shift ``P`` and ``d = (P - I) phi + 2 pi e_n``, every circulant
``M`` commutes with ``P - I``; for V1/V2 the constant terms cancel (``(P - I) b = 2 pi (C - I)
e_n`` and ``(P - I) g = 2 pi D e_n``), so the gaps obey the *same* circulant flow as the phase
error: ``d' = G d`` with ``G = K_phi (C - I)`` (V1) and ``G = K_phi (C - I) + f D`` (V2).
Row i of ``G``: ``(K + f)/2`` on ``d_{i+1}``, ``-K`` on ``d_i``, ``(K - f)/2`` on ``d_{i-1}``.

* ``G`` Metzler (off-diagonals >= 0) with zero row sums ``=>`` ``exp(G t)`` is row-stochastic
  and nonnegative, so ``min_i d_i(t) >= min_i d_i(0) > 0``: the order is kept forever.
* ``n >= 3`` and ``f > K``: at the boundary point ``d = 2 pi e_{i-1}`` the field is
  ``d_i' = (K - f) pi < 0``, so nearby interior initial phases cross (constructive below).

Version 3 (``w = (P - I) Omega^r``): ``w' = K_Omega (C - I) d``,
``d' = w + (P - I) xi + K_phi (C - I) d``; a second-order flow, no positivity in general.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import sympy as sp
from scipy.linalg import expm
from scipy.optimize import minimize

from proofs.reference import TWO_PI, Case, first_crossing, gaps, min_gap, ring

K, f = sp.symbols("K_phi f", positive=True)


def gap_matrix_taps() -> dict[str, sp.Expr]:
    """Taps of the V2 gap matrix ``G = K (C - I) + f D`` for ``n >= 3`` (V1: ``f = 0``).

    Derived from the neighbour formulas: ``phi_i' = f (d_i + d_{i-1})/2 + K (d_i - d_{i-1})/2``
    and ``d_i' = phi_{i+1}' - phi_i'``, expanded and collected on ``d_{i-1}, d_i, d_{i+1}``.
    """
    dm, d0, dp = sp.symbols("d_im1 d_i d_ip1")
    dpp = sp.symbols("d_ip2_unused")  # noqa: F841 - documents that d_{i+2} does not appear

    def rate(d_ahead: sp.Expr, d_behind: sp.Expr) -> sp.Expr:
        return f * (d_ahead + d_behind) / 2 + K * (d_ahead - d_behind) / 2

    dd = sp.expand(rate(dp, d0) - rate(d0, dm))
    return {"succ": sp.factor(dd.coeff(dp)), "self": dd.coeff(d0), "pred": sp.factor(dd.coeff(dm)),
            "row_sum": sp.simplify(dd.coeff(dp) + dd.coeff(d0) + dd.coeff(dm))}


def gap_matrix_numeric(n: int, kphi: float, fval: float) -> np.ndarray:
    """``K_phi (C - I) + f D`` as a float matrix (the gap-flow matrix for V1 ``f = 0``, V2)."""
    C, D, _, _ = ring(n)
    return kphi * (C - np.eye(n)) + fval * D


def gap_flow_matches(case: Case, t: float) -> float:
    """Max deviation between the exact phase flow's gaps and ``exp(G t) d(0)`` (V1/V2)."""
    from proofs.reference import trajectory

    fval = 0.0 if case.version == 1 else 1.0 / case.s
    G = gap_matrix_numeric(case.n, case.K_phi, fval)
    d0 = gaps(np.asarray(case.phi0))
    _, z = trajectory(case, t, samples=2)
    return float(np.max(np.abs(gaps(z[-1, :case.n]) - expm(G * t) @ d0)))


def v2_counterexample(n: int = 3, kphi: float = 0.5, s: float = 0.5, eps: float = 0.25) -> Case:
    """Version 2 initial phases that cross when ``f = 1/s > K_phi`` (``n >= 3``).

    Gaps ``d_1 = eps`` (the one that closes), ``d_0 = d_n`` large and the rest ``eps``.
    """
    d = np.full(n, eps)
    d[-1] = TWO_PI - (n - 1) * eps
    phi0 = np.concatenate([[0.0], np.cumsum(d[:-1])])
    return Case(version=2, phi0=tuple(float(p) for p in phi0), K_phi=kphi, s=s)


def _phases_from_z(z: np.ndarray) -> np.ndarray:
    w = np.exp(z - z.max())
    d = TWO_PI * w / w.sum()
    return np.concatenate([[0.0], np.cumsum(d[:-1])])


def kernel_min(G: np.ndarray, t_end: float, samples: int = 801) -> tuple[float, float]:
    """``min_{t in [0, t_end], i, j} exp(G t)_{ij}`` and the time where it is reached.

    Over the open simplex of initial gaps (``d > 0``, ``sum d = 2 pi``), ``min_i d_i(t)`` is a
    linear function of ``d(0)``, minimised at a vertex ``2 pi e_j``: the worst initial phases
    for a linear gap flow are given *exactly* by the most negative kernel entry. A negative
    entry means a crossing from initial phases near that vertex.
    """
    step = expm(G * (t_end / (samples - 1)))
    F = np.eye(G.shape[0])
    best = (0.0, 0.0)
    for k in range(samples):
        m = float(F.min())
        if m < best[0]:
            best = (m, k * t_end / (samples - 1))
        F = step @ F
    return best


def v2_ratio_threshold(n: int, lo: float = 0.2, hi: float = 5.0, iters: int = 40) -> float:
    """Numeric bisection for the smallest ``f / K_phi`` with a negative gap kernel (V2).

    Time rescaling ``t -> K_phi t`` makes the kernel depend on ``f / K_phi`` only; the exact
    answer (Metzler) is 1 for ``n >= 3`` and none (``inf``) for ``n <= 2``.
    """
    def neg(r: float) -> bool:
        return kernel_min(gap_matrix_numeric(n, 1.0, r), 4.0, 401)[0] < -1e-12

    if not neg(hi):
        return float("inf")
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if neg(mid) else (mid, hi)
    return float(hi)


def v2_metzler_threshold(n: int) -> float:
    """The smallest ``f / K_phi`` at which ``G = K_phi (C - I) + f D`` (the Appendix's C and
    D, :func:`proofs.reference.ring`) gets a negative off-diagonal entry; ``inf`` if none.

    The entries are affine in ``f``, so the threshold is exact. It is the boundary of the
    order-kept region: for small t, ``exp(G t) = I + G t + O(t^2)`` has a negative entry
    exactly when ``G`` does, and a nonnegative ``exp(G t)`` keeps every gap positive.
    """
    base, slope = gap_matrix_numeric(n, 1.0, 0.0), gap_matrix_numeric(n, 1.0, 1.0)
    slope = slope - base
    off = ~np.eye(n, dtype=bool)
    falling = off & (slope < 0)
    if not falling.any():
        return float("inf")
    return float(np.min(-base[falling] / slope[falling]))


def search_crossing(case_of: Callable[[np.ndarray], Case], dim: int, rng: np.random.Generator,
                    t_end: float = 10.0, starts: int = 3, maxfev: int = 300) -> dict:
    """Minimise the smallest gap over ``[0, t_end]`` over free parameters (Nelder-Mead).

    ``case_of(x)`` builds a case from ``x`` (use :func:`phases_from_free` for the phases, so
    they increase in ``[0, 2 pi)``). The objective is the smallest gap divided by the
    smallest initial gap: it is ``>= 1`` under the min principle and ``< 0`` at a crossing.
    """
    def obj(x: np.ndarray) -> float:
        c = case_of(x)
        d0 = gaps(np.asarray(c.phi0)).min()
        m, _ = min_gap(c, t_end, samples=201)
        return m / max(d0, 1e-9)

    best = None
    for _ in range(starts):
        r = minimize(obj, rng.normal(0.0, 1.0, dim), method="Nelder-Mead",
                     options={"maxfev": maxfev, "xatol": 1e-3, "fatol": 1e-4})
        if best is None or r.fun < best[0]:
            best = (float(r.fun), r.x)
    return {"case": case_of(best[1]), "ratio": best[0]}


def phases_from_free(z: np.ndarray) -> tuple[float, ...]:
    """Increasing phases in ``[0, 2 pi)`` from free variables (softmax of the gaps)."""
    return tuple(float(p) for p in _phases_from_z(np.asarray(z, float)))


def v3_kernel_min(n: int, ratio: float, t_end: float = 40.0, samples: int = 2001) -> float:
    """``min_{t, i, j} F(t)_{ij}`` for Version 3 with ``xi = 0``, ``Omega^r(0) = 0``, ``K_phi = 1``.

    ``d(t) = F(t) d(0)``, ``F`` the (d, d) block of ``exp`` of ``[[K_phi L, I], [K_Omega L, 0]]``
    in the variables ``(d, w)``; time rescaling ``t -> K_phi t`` shows the answer depends on
    ``ratio = K_Omega / K_phi^2`` only. A negative entry means a crossing for some initial order.
    """
    C, _, _, _ = ring(n)
    L = C - np.eye(n)
    A = np.block([[L, np.eye(n)], [ratio * L, np.zeros((n, n))]])
    step = expm(A * (t_end / (samples - 1)))
    F = np.eye(2 * n)[:, :n]
    worst = 0.0
    for _ in range(samples):
        worst = min(worst, float(F[:n].min()))
        F = step @ F
    return worst


def v3_ratio_threshold(n: int, lo: float = 1e-3, hi: float = 1e3, iters: int = 30) -> float:
    """Bisection (in log) for the largest ``K_Omega/K_phi^2`` with ``F(t) >= 0`` (``xi = 0``)."""
    if v3_kernel_min(n, hi) >= -1e-12:
        return float("inf")
    for _ in range(iters):
        mid = np.sqrt(lo * hi)
        if v3_kernel_min(n, mid) < -1e-9:
            hi = mid
        else:
            lo = mid
    return float(np.sqrt(lo * hi))


def v3_counterexample_equal_xi(n: int = 4, kphi: float = 1.0, kom: float = 10.0,
                               t_end: float = 20.0, eps: float = 0.1) -> Case:
    """Version 3, ``xi = 0``: initial gaps on the column where ``F(t)`` is most negative."""
    C, _, _, _ = ring(n)
    L = C - np.eye(n)
    A = np.block([[kphi * L, np.eye(n)], [kom * L, np.zeros((n, n))]])
    best = (0.0, 0, 0)
    for tt in np.linspace(0.0, t_end, 801):
        F = expm(A * tt)[:n, :n]
        i, j = np.unravel_index(np.argmin(F), F.shape)
        if F[i, j] < best[0]:
            best = (float(F[i, j]), int(i), int(j))
    _, _, j = best
    d = np.full(n, eps)
    d[j] = TWO_PI - (n - 1) * eps
    # rotate so that the big gap is the wrap gap d_n (phases increasing from 0)
    d = np.roll(d, n - 1 - j)
    phi0 = np.concatenate([[0.0], np.cumsum(d[:-1])])
    return Case(version=3, phi0=tuple(float(p) for p in phi0), K_phi=kphi, K_Omega=kom,
                xi=tuple([0.0] * n))


def v3_forcing_counterexample(n: int = 4, kphi: float = 1.0, kom: float = 0.5,
                              xi1: float = 2.0, eps: float = 0.1) -> Case:
    """Version 3 with a single forcing robot (``xi = (xi1, 0, ..., 0)``), ``n >= 4``.

    Robot 1 is pushed forward onto robot 2 (gap ``d_1 = eps``), the other small gaps keep the
    ``K_phi`` restoring term at most ``K_phi eps``, so ``d_1' (0) <= -xi1 + 2 K_phi eps``.
    """
    d = np.full(n, eps)
    d[2 % n] = TWO_PI - (n - 1) * eps  # big gap not adjacent to d_1 when n >= 4
    phi0 = np.concatenate([[0.0], np.cumsum(d[:-1])])
    xi = [0.0] * n
    xi[0] = xi1
    return Case(version=3, phi0=tuple(float(p) for p in phi0), K_phi=kphi, K_Omega=kom,
                xi=tuple(xi))


def crossing_record(case: Case, t_end: float) -> dict:
    """The documented counterexample object, with ``t_cross`` from the exact flow."""
    tc = first_crossing(case, t_end)
    m, tm = min_gap(case, t_end)
    rec = case.as_dict(tc)
    rec["min_gap"] = m
    return rec
