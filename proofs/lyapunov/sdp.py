"""Lyapunov certificates by SDP (cvxpy; Clarabel, SCS as fallback).

A certificate for ``e' = A e`` on the invariant subspace ``1'e = 0`` (Appendix) is a pair
``(P, alpha)`` with ``P > 0`` and ``A'P + PA + 2 alpha P <= 0`` there; then
``e'Pe`` decays at least like ``exp(-2 alpha t)``. The largest ``alpha`` is found by
bisection on the quasi-convex feasibility problem (each candidate accepted only when the
solver's ``P`` also passes an eigenvalue check in numpy).

* :func:`full_certificate` - one SDP in the ``(n-1)``- (or ``2(n-1)``-) dimensional
  restriction ``A_s = U'AU`` (``U`` an orthonormal basis of ``1-perp``).
* :func:`reduced_certificate` - the ring's symmetry: in the real Fourier basis ``A`` is block
  diagonal (:func:`proofs.lyapunov.ring.mode_blocks`); one vectorised problem with one
  ``1 x 1`` or ``2 x 2`` block per frequency (2 x 2 PSD constraints as second-order cones).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from proofs.lyapunov import ring

DENSE_LIMIT = 2048  # largest state dimension for which dense A, P, basis are formed
EPS = 1e-7  # strictness margin of the LMIs, relative to the scale of A
SOLVERS = ("CLARABEL", "SCS")
BACKOFF = 1e-3  # certified alpha = (1 - BACKOFF) * bisection result: strict margins


@dataclass
class Certificate:
    """A Lyapunov certificate for the Appendix error dynamics of one version and ``n``.

    ``A``, ``P`` and ``basis`` are dense full-space matrices (``None`` above
    :data:`DENSE_LIMIT`); ``A_blocks``/``P_blocks`` hold the per-frequency blocks for the
    reduced and all-n methods (``k = 1 .. n//2``, see :func:`ring.mode_blocks`).
    """

    version: int
    n: int
    gains: ring.Gains
    method: str
    alpha: float
    exact: float
    A: np.ndarray | None = None
    P: np.ndarray | None = None
    basis: np.ndarray | None = None
    A_blocks: np.ndarray | None = None
    P_blocks: np.ndarray | None = None
    residuals: dict[str, float] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def ratio(self) -> float:
        """``alpha / exact`` (1 for ``n = 1`` where both are infinite)."""
        if not np.isfinite(self.exact):
            return 1.0
        return self.alpha / self.exact


def solve(prob: cp.Problem, solvers: tuple[str, ...] = SOLVERS) -> str | None:
    """Solve ``prob`` with the first solver that succeeds; returns its name or ``None``."""
    for name in solvers:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                prob.solve(solver=name)
        except (cp.error.SolverError, MemoryError, ValueError):
            continue
        if prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return name
    return None


def bisect(feasible: Callable[[float], bool], hi: float, *, rtol: float = 2e-4,
           max_iter: int = 60, guess: float = 0.9) -> float:
    """Largest ``alpha`` in ``[0, hi]`` with ``feasible(alpha)`` (quasi-convex: the
    feasible set is an interval ``[0, alpha*)``); returns ``0`` if even ``0`` fails.
    ``guess * hi`` is tried first as the lower end (the bracket is usually tight)."""
    lo = guess * hi
    if not feasible(lo):
        hi, lo = lo, 0.0
        if not feasible(lo):
            return 0.0
    elif feasible(hi):
        return hi
    for _ in range(max_iter):
        if hi - lo <= rtol * hi:
            break
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return lo


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + X.T)


def lmi_margins(A: np.ndarray, P: np.ndarray, alpha: float) -> tuple[float, float]:
    """``(lambda_min(P), lambda_max(A'P + PA + 2 alpha P))`` by numpy eigenvalues."""
    return (float(np.linalg.eigvalsh(_sym(P))[0]),
            float(np.linalg.eigvalsh(_sym(A.T @ P + P @ A + 2 * alpha * P))[-1]))


def max_decay_certificate(A: np.ndarray, *, hi: float | None = None,
                          rtol: float = 2e-4) -> tuple[float, np.ndarray, str]:
    """Largest certified decay rate of a Hurwitz ``A`` (any small dense matrix).

    Solves ``P >= I``, ``A'P + PA + 2 alpha P <= -eps I`` for bisected ``alpha``; the
    scale of ``A`` is normalised first. ``hi`` brackets the search (default: the spectral
    abscissa with 2% slack - only a bracket, feasibility decides).
    """
    d = A.shape[0]
    scale = float(np.max(np.abs(A))) or 1.0
    An = A / scale
    if hi is None:
        hi = max(-float(np.max(np.linalg.eigvals(An).real)), 1e-12) * 1.02
    else:
        hi = hi / scale
    X = cp.Variable((d, d), symmetric=True)
    a = cp.Parameter(nonneg=True)
    L = An.T @ X + X @ An + 2 * a * X
    prob = cp.Problem(cp.Minimize(0), [X >> np.eye(d), -L >> EPS * np.eye(d)])
    best: dict[str, Any] = {}

    # Clarabel (interior point) while it fits in memory; it reports numerical failure at
    # infeasible points, which counts as infeasible (no slow first-order fallback there).
    solvers = ("CLARABEL",) if d <= 100 else ("SCS",)

    def feasible(alpha: float) -> bool:
        a.value = alpha
        name = solve(prob, solvers)
        if name is None or X.value is None:
            return False
        P = _sym(X.value)
        pmin, lmax = lmi_margins(An, P, alpha)
        ok = pmin > 0 and lmax < 0
        if ok and alpha >= best.get("alpha", -1.0):
            best.update(alpha=alpha, P=P, solver=name)
        return ok

    bisect(feasible, hi, rtol=rtol)
    if "P" not in best:
        raise RuntimeError("no Lyapunov certificate found (is A Hurwitz on the subspace?)")
    return (1 - BACKOFF) * best["alpha"] * scale, best["P"], best["solver"]


def full_certificate(version: int, n: int, gains: ring.Gains) -> Certificate:
    """Naive method: one SDP on the ``1-perp`` restriction of the full ``A`` (Appendix)."""
    t0 = time.perf_counter()
    A = ring.error_dynamics(version, n, gains)
    W = ring.subspace_basis(version, n)
    exact = ring.exact_rate(version, n, gains)
    if W.shape[1] == 0:
        return Certificate(version, n, gains, "full", float("inf"), exact, A=A,
                           P=np.eye(A.shape[0]), basis=W, seconds=time.perf_counter() - t0)
    As = W.T @ A @ W
    alpha, Ps, solver = max_decay_certificate(As)
    one = np.eye(A.shape[0]) - W @ W.T  # projector on span of the 1 direction(s)
    P = W @ Ps @ W.T + one
    cert = Certificate(version, n, gains, "full", alpha, exact, A=A, P=P, basis=W,
                       info={"solver": solver, "P_sub": Ps})
    cert.seconds = time.perf_counter() - t0
    return cert


def _blocks_lmi(Ab: np.ndarray, a: cp.Parameter, eps: float, w: np.ndarray
                ) -> tuple[list[cp.Constraint], list[cp.Variable]]:
    """Vectorised constraints ``P_k >= I`` and ``-(A_k'P_k + P_k A_k + 2 w_k a P_k) >= eps I``
    for blocks ``A_k`` of size 1 or 2 (a 2 x 2 PSD constraint ``[[x, y], [y, z]] >= 0``
    is the cone ``x + z >= ||(x - z, 2y)||``)."""
    N, b, _ = Ab.shape
    if b == 1:
        p = cp.Variable(N)
        lmi = -(cp.multiply(2 * Ab[:, 0, 0], p) + 2 * cp.multiply(w, a * p))
        return [p >= 1, lmi >= eps], [p]
    p, q, r = cp.Variable(N), cp.Variable(N), cp.Variable(N)
    a11, a12, a21, a22 = Ab[:, 0, 0], Ab[:, 0, 1], Ab[:, 1, 0], Ab[:, 1, 1]
    m11 = -(2 * (cp.multiply(a11, p) + cp.multiply(a21, q)) + 2 * cp.multiply(w, a * p)) - eps
    m22 = -(2 * (cp.multiply(a12, q) + cp.multiply(a22, r)) + 2 * cp.multiply(w, a * r)) - eps
    m12 = -(cp.multiply(a12, p) + cp.multiply(a11 + a22, q) + cp.multiply(a21, r)
            + 2 * cp.multiply(w, a * q))
    cons = [cp.SOC(p + r - 2, cp.vstack([p - r, 2 * q]), axis=0),
            cp.SOC(m11 + m22, cp.vstack([m11 - m22, 2 * m12]), axis=0)]
    return cons, [p, q, r]


def block_margins(Ab: np.ndarray, Pb: np.ndarray, alpha: float | np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Per-block ``lambda_min(P_k)`` and ``lambda_max(A_k'P_k + P_k A_k + 2 alpha P_k)``
    (closed-form 2 x 2 eigenvalues, vectorised)."""
    alpha = np.asarray(alpha, dtype=float).reshape(-1, 1, 1)
    L = np.einsum("kji,kjl->kil", Ab, Pb)
    L = L + np.transpose(L, (0, 2, 1)) + 2 * alpha * Pb
    return _eig2(Pb)[0], _eig2(L)[1]


def _eig2(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if S.shape[1] == 1:
        return S[:, 0, 0], S[:, 0, 0]
    x, y, z = S[:, 0, 0], 0.5 * (S[:, 0, 1] + S[:, 1, 0]), S[:, 1, 1]
    mid, rad = 0.5 * (x + z), np.hypot(0.5 * (x - z), y)
    return mid - rad, mid + rad


def balance(Ab: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-block diagonal similarity and scale: ``A_k = T_k^{-1} (s_k Ahat_k) T_k`` with
    ``|Ahat_k|`` balanced and of unit size, so that blocks of very different speed (the
    slowest ring mode of ``n = 10^4`` is ``10^8`` times slower than the fastest) are solved
    to the same relative accuracy. Returns ``(Ahat, T, s)``; ``T`` has shape ``(N, b)``."""
    N, b, _ = Ab.shape
    T = np.ones((N, b))
    if b == 2:
        num, den = np.abs(Ab[:, 1, 0]), np.abs(Ab[:, 0, 1])
        ok = (num > 0) & (den > 0)
        T[ok, 0] = np.sqrt(num[ok] / den[ok])
    At = Ab * T[:, :, None] / T[:, None, :]
    s = np.max(np.abs(At), axis=(1, 2))
    s[s == 0] = 1.0
    return At / s[:, None, None], T, s


def solve_blocks(Ab: np.ndarray, hi: float, *, rtol: float = 2e-4
                 ) -> tuple[float, np.ndarray, str]:
    """Largest common ``alpha`` and blocks ``P_k`` for block-diagonal ``A`` (one problem,
    ``alpha`` a DPP parameter so that bisection re-solves without recompiling).

    Block ``k`` is solved as ``Q_k >= I``, ``Ahat_k'Q_k + Q_k Ahat_k + 2 (alpha/s_k) Q_k
    <= -eps I`` (see :func:`balance`) and ``P_k = T_k Q_k T_k``, which satisfies
    ``A_k'P_k + P_k A_k + 2 alpha P_k <= 0``.
    """
    An, T, s = balance(Ab)
    a = cp.Parameter(nonneg=True)
    cons, vars_ = _blocks_lmi(An, a, EPS, 1.0 / s)
    prob = cp.Problem(cp.Minimize(0), cons)
    best: dict[str, Any] = {}

    def feasible(alpha: float) -> bool:
        a.value = alpha
        name = solve(prob)
        if name is None or vars_[0].value is None:
            return False
        if len(vars_) == 1:
            Qb = vars_[0].value.reshape(-1, 1, 1)
        else:
            p, q, r = (v.value for v in vars_)
            Qb = np.stack([np.stack([p, q], -1), np.stack([q, r], -1)], -2)
        pmin, lmax = block_margins(An, Qb, alpha / s)
        ok = bool(np.all(pmin > 0) and np.all(lmax < 0))
        if ok and alpha >= best.get("alpha", -1.0):
            best.update(alpha=alpha, Q=Qb, solver=name)
        return ok

    bisect(feasible, hi, rtol=rtol)
    if "Q" not in best:
        raise RuntimeError("no block certificate found")
    Pb = best["Q"] * T[:, :, None] * T[:, None, :]
    return (1 - BACKOFF) * best["alpha"], Pb, best["solver"]


def reduced_certificate(version: int, n: int, gains: ring.Gains, *,
                        dense: bool | None = None) -> Certificate:
    """Symmetry-reduced method: independent blocks per frequency, assembled into ``P``.

    The bracket for the bisection is the smallest block spectral abscissa (+2%).
    """
    t0 = time.perf_counter()
    exact = ring.exact_rate(version, n, gains)
    dim = n * (2 if version == 3 else 1)
    if dense is None:
        dense = dim <= DENSE_LIMIT
    if n < 2:
        A = ring.error_dynamics(version, n, gains)
        return Certificate(version, n, gains, "reduced", float("inf"), exact, A=A,
                           P=np.eye(dim), basis=ring.subspace_basis(version, n),
                           seconds=time.perf_counter() - t0)
    Ab = ring.mode_blocks(version, n, gains)
    hi = 1.02 * float(np.min(-np.max(np.linalg.eigvals(Ab).real, axis=1)))
    alpha, Pb, solver = solve_blocks(Ab, hi)
    cert = Certificate(version, n, gains, "reduced", alpha, exact, A_blocks=Ab,
                       P_blocks=Pb, info={"solver": solver, "blocks": int(len(Ab))})
    if dense:
        cert.A = ring.error_dynamics(version, n, gains)
        cert.P = ring.assemble(version, n, Pb)
        cert.basis = ring.subspace_basis(version, n)
    cert.seconds = time.perf_counter() - t0
    return cert
