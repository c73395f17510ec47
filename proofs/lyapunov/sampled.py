"""Sampled-data planner: discrete-time Lyapunov certificates and stability bounds.

The planner as implemented steps the phases (and ``Omega^r`` in Version 3) by explicit
Euler at period ``h``, both from the state at step ``k``; the radius is stepped exactly and
does not enter the phase error. With ``(C - I) 1 = 0`` and ``(C - I) g = D b`` (Appendix)
the error recursion is exactly ``e_{k+1} = (I + h A) e_k`` with ``A`` of
:func:`proofs.lyapunov.ring.error_dynamics`. Per frequency, with ``a = K_phi h``:

* Version 1: ``1 - a m``; stable iff ``a m < 2`` for every mode: ``a < 2 / m_max``
  (``m_max = 2`` for even ``n``, ``1 + cos(pi/n)`` for odd ``n``).
* Version 2 (``b = f h = h/s``): ``1 - a m +- i b sin``; stable iff
  ``(1 - a m)^2 + b^2 sin^2 < 1``, i.e. ``a in ((1 - r)/m, (1 + r)/m)``,
  ``r = sqrt(1 - b^2 sin^2)`` - an upper and a (small) lower bound on ``K_phi h``.
* Version 3 (``b = K_Omega h^2``, scaled state ``(h e_Omega, e_phi)``): ``[[1, b], [-m,
  1 - a m]]``, characteristic ``z^2 - (2 - a m) z + 1 - (a - b) m``. Jury: ``b m > 0``,
  ``0 < (a - b) m < 2`` and ``(2a - b) m < 4``: ``b < a < min(b + 2/m, 2/m + b/2)``, so
  ``K_phi h < 2/m_max + K_Omega h^2 / 2`` and ``K_Omega h < K_phi``.

Certificates: per block, ``P_k > 0`` with ``M_k' P_k M_k <= rho^2 P_k`` (Schur form
``[[rho^2 P, M'P], [P M, P]] >= 0``); the largest stable ``a`` is bisected on SDP
feasibility with ``rho = 1``.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from proofs.lyapunov import ring
from proofs.lyapunov.sdp import bisect, solve


def euler_blocks(version: int, n: int, a: float, b: float = 0.0) -> np.ndarray:
    """Per-frequency blocks of the Euler error map (scaled state for Version 3).

    ``a = K_phi h``; ``b = h/s`` (Version 2) or ``K_Omega h^2`` (Version 3)."""
    k = ring.frequencies(n)
    m = ring.mode_m(n, k)
    if version == 1:
        return (1 - a * m).reshape(-1, 1, 1)
    out = np.zeros((len(k), 2, 2))
    if version == 2:
        sn = ring.mode_sin(n, k)
        sn[2 * k == n] = 0.0
        out[:, 0, 0] = out[:, 1, 1] = 1 - a * m
        out[:, 0, 1], out[:, 1, 0] = b * sn, -b * sn
        return out
    out[:, 0, 0] = 1.0
    out[:, 0, 1] = b
    out[:, 1, 0] = -m
    out[:, 1, 1] = 1 - a * m
    return out


def euler_matrix(version: int, n: int, gains: ring.Gains, h: float) -> np.ndarray:
    """Full Euler error map ``I + h A`` in the unscaled state (Appendix error vectors)."""
    A = ring.error_dynamics(version, n, gains)
    return np.eye(A.shape[0]) + h * A


def spectral_radius(version: int, n: int, a: float, b: float = 0.0) -> float:
    """Largest eigenvalue modulus of the Euler map on ``1'e = 0``."""
    return float(np.max(np.abs(np.linalg.eigvals(euler_blocks(version, n, a, b)))))


def a_max_closed_form(version: int, n: int, b: float = 0.0) -> float:
    """Largest stable ``K_phi h`` from the per-mode conditions in the module docstring."""
    k = ring.frequencies(n)
    m = ring.mode_m(n, k)
    if version == 1:
        return float(np.min(2 / m))
    if version == 2:
        sn = ring.mode_sin(n, k)
        sn[2 * k == n] = 0.0
        if np.any(b * np.abs(sn) >= 1):
            return 0.0
        return float(np.min((1 + np.sqrt(1 - (b * sn) ** 2)) / m))
    return float(np.min(np.minimum(b + 2 / m, 2 / m + b / 2)))


def a_min_closed_form(version: int, n: int, b: float = 0.0) -> float:
    """Smallest stable ``K_phi h`` (Version 1: 0; Version 2: ``max (1 - r)/m``;
    Version 3: ``b``, i.e. ``K_Omega h < K_phi``)."""
    if version == 1:
        return 0.0
    k = ring.frequencies(n)
    if version == 2:
        m, sn = ring.mode_m(n, k), ring.mode_sin(n, k)
        sn[2 * k == n] = 0.0
        return float(np.max((1 - np.sqrt(np.maximum(1 - (b * sn) ** 2, 0))) / m))
    return float(b)


def dlyap_problem(blocks_of_a, nblk: int, bsz: int, rho: float = 1.0, eps: float = 1e-7):
    """Build the SDP ``P_k >= I``, ``[[rho^2 P_k, M_k'P_k], [P_k M_k, P_k]] >= eps I`` with
    ``M_k = M0_k + a M1_k`` affine in the parameter ``a``; returns ``(prob, a, P)``."""
    M0, M1 = blocks_of_a
    a = cp.Parameter()
    Ps = [cp.Variable((bsz, bsz), symmetric=True) for _ in range(nblk)]
    cons = []
    for k, P in enumerate(Ps):
        PM = P @ M0[k] + a * (P @ M1[k])
        S = cp.bmat([[rho**2 * P, PM.T], [PM, P]])
        cons += [P >> np.eye(bsz), 0.5 * (S + S.T) >> eps * np.eye(2 * bsz)]
    return cp.Problem(cp.Minimize(0), cons), a, Ps


def certified_a_max(version: int, n: int, b: float = 0.0, *, rtol: float = 1e-4
                    ) -> tuple[float, list[np.ndarray]]:
    """Largest ``a = K_phi h`` for which a discrete-time Lyapunov certificate exists
    (SDP feasibility, bisected); returns it and the blocks ``P_k`` at that ``a``."""
    M0 = euler_blocks(version, n, 0.0, b)
    M1 = euler_blocks(version, n, 1.0, b) - M0
    bsz = M0.shape[1]
    prob, a, Ps = dlyap_problem((M0, M1), len(M0), bsz)
    lo = max(a_min_closed_form(version, n, b), 0.0)
    hi = 1.02 * a_max_closed_form(version, n, b) + 1e-9
    start = lo + 0.5 * (hi / 1.02 - lo)  # a stable design point to bisect from
    best: dict[str, object] = {}

    def feasible(delta: float) -> bool:
        val = start + delta
        a.value = val
        if solve(prob, ("CLARABEL",)) is None or Ps[0].value is None:
            return False
        P = [np.asarray(p.value) for p in Ps]
        M = M0 + val * M1
        ok = all(np.linalg.eigvalsh(p)[0] > 0
                 and np.linalg.eigvalsh(Mk.T @ p @ Mk - p)[-1] < 0
                 for p, Mk in zip(P, M, strict=True))
        if ok:
            best.update(a=val, P=P)
        return ok

    bisect(feasible, hi - start, rtol=rtol)
    if "P" not in best:
        raise RuntimeError("no discrete-time certificate")
    return float(best["a"]), best["P"]  # type: ignore[return-value]


def contraction_certificate(version: int, n: int, a: float, b: float = 0.0,
                            *, rtol: float = 1e-4) -> tuple[float, list[np.ndarray]]:
    """Smallest certified per-step contraction ``rho`` (``e'Pe`` shrinks by ``rho^2``)."""
    M = euler_blocks(version, n, a, b)
    bsz = M.shape[1]
    best: dict[str, object] = {}

    def feasible(x: float) -> bool:  # x = 1 - rho
        rho = 1.0 - x
        prob, par, Ps = dlyap_problem((M, np.zeros_like(M)), len(M), bsz, rho)
        par.value = 0.0
        if solve(prob, ("CLARABEL",)) is None or Ps[0].value is None:
            return False
        P = [np.asarray(p.value) for p in Ps]
        ok = all(np.linalg.eigvalsh(Mk.T @ p @ Mk - rho**2 * p)[-1] <= 0
                 and np.linalg.eigvalsh(p)[0] > 0 for p, Mk in zip(P, M, strict=True))
        if ok:
            best.update(rho=rho, P=P)
        return ok

    bisect(feasible, 1.0, rtol=rtol)
    if "P" not in best:
        raise RuntimeError("the Euler map is not certified stable")
    return float(best["rho"]), best["P"]  # type: ignore[return-value]


def simulate_phases(version: int, n: int, gains: ring.Gains, h: float, steps: int,
                    rng: np.random.Generator, amplitude: float = 1e-6,
                    xi: np.ndarray | None = None) -> np.ndarray:
    """Step the Appendix recursion ``phi_{k+1} = phi_k + h phi'_k`` (with ``b``, ``g``,
    fixed indexing) from a small perturbation of the splay state; returns
    ``max_i |e_phi,i|`` at every step."""
    C, D = ring.circulant_C(n), ring.circulant_D(n)
    bvec = np.zeros(n)
    bvec[0], bvec[-1] = -np.pi, np.pi
    gvec = np.zeros(n)
    gvec[0], gvec[-1] = np.pi, np.pi
    phi = 2 * np.pi * np.arange(n) / n + amplitude * rng.standard_normal(n)
    Om = np.zeros(n)
    xi = np.zeros(n) if xi is None else np.asarray(xi, dtype=float)
    out = np.empty(steps + 1)
    for k in range(steps + 1):
        e = C @ phi + bvec - phi
        out[k] = np.max(np.abs(e))
        if version == 1:
            dphi, dOm = gains.Omega + gains.K_phi * e, 0.0
        elif version == 2:
            dphi, dOm = (D @ phi + gvec) / gains.s + gains.K_phi * e, 0.0
        else:
            dphi, dOm = Om + gains.K_phi * e + xi, gains.K_Omega * e
        phi = phi + h * dphi
        Om = Om + h * dOm
    return out


def b_range_closed_form(n: int, a: float) -> tuple[float, float]:
    """Version 3: the stable interval of ``b = K_Omega h^2`` at ``a = K_phi h``:
    ``max(0, a - 2/m_max, 2a - 4/m_max) < b < a`` (empty if the ends cross)."""
    m = float(np.max(ring.mode_m(n, ring.frequencies(n))))
    return max(0.0, a - 2 / m, 2 * a - 4 / m), a


def certified_b_max(n: int, a: float, *, rtol: float = 1e-4) -> float:
    """Version 3: largest ``b = K_Omega h^2`` with a discrete-time certificate at
    ``a = K_phi h`` (SDP feasibility, bisected from the middle of the stable range)."""
    M0 = euler_blocks(3, n, a, 0.0)
    M1 = euler_blocks(3, n, a, 1.0) - M0
    prob, par, Ps = dlyap_problem((M0, M1), len(M0), 2)
    lo, hi = b_range_closed_form(n, a)
    start = 0.5 * (lo + hi)
    best: dict[str, float] = {}

    def feasible(delta: float) -> bool:
        par.value = start + delta
        if solve(prob, ("CLARABEL",)) is None or Ps[0].value is None:
            return False
        M = M0 + (start + delta) * M1
        ok = all(np.linalg.eigvalsh(np.asarray(p.value))[0] > 0 and
                 np.linalg.eigvalsh(Mk.T @ np.asarray(p.value) @ Mk - np.asarray(p.value))[-1]
                 < 0 for p, Mk in zip(Ps, M, strict=True))
        if ok:
            best["b"] = start + delta
        return ok

    bisect(feasible, 1.02 * hi - start, rtol=rtol)
    if "b" not in best:
        raise RuntimeError("no discrete-time certificate")
    return best["b"]
