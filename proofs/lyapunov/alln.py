"""All-n Lyapunov certificates: one polynomial family valid for every team size.

Every ring mode is a point ``sigma = sqrt(1 - cos(2 pi k/n)) in (0, sqrt 2]`` of one
parametrised per-mode problem (Appendix: ``C - I -> -sigma^2``). We certify that problem
over the whole interval at once, with ``Q(sigma)`` polynomial, and instantiate at any ``n``.

Per-mode forms (``T`` a diagonal similarity):

* Versions 1 and 2: ``P_k = q(sigma_k) I`` (a complex 1 x 1 block: the skew part ``f D``
  cancels in ``A'P + PA``); ``A'P + PA + 2 alpha P = 2 q (alpha - K_phi sigma^2)``.
* Version 3: ``A_k = [[0, K_Omega], [-sigma^2, -K_phi sigma^2]]``, ``T = diag(sigma, r)``
  (``r`` a rational near ``sqrt(K_Omega)``): ``T A T^-1 = sigma Ahat(sigma)``,
  ``Ahat = [[0, K_Omega/r], [-r, -K_phi sigma]]`` and ``P_k = T Q(sigma_k) T``.

Rate profiles on a cover of ``[0, 17/12] \\supset [0, sqrt 2]`` by intervals: on the first,
``alpha(sigma) = c sigma^2`` (the true rate of slow modes is ``K_phi sigma^2`` or
``K_phi sigma^2 / 2``); on the others ``alpha = c`` constant. For each interval a
bisection on ``c`` with the matrix S-procedure (a univariate matrix polynomial ``F >= 0``
on ``[lo, hi]`` iff ``F = S0 + (sigma - lo)(hi - sigma) S1`` - or ``(sigma - lo) S0 +
(hi - sigma) S1`` for odd degree - with ``S0, S1`` sums of squares, Gram matrices PSD).
At ``n``: ``alpha_n = min_k alpha(sigma_k)``, valid for all blocks because
``L_k(alpha_n) <= L_k(alpha(sigma_k)) <= 0``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction

import cvxpy as cp
import numpy as np

from proofs.lyapunov import ring
from proofs.lyapunov.sdp import Certificate, bisect, solve

HI_END = Fraction(17, 12)  # rational upper end of the mode interval, > sqrt(2)
DEGREE = 4  # degree of Q(sigma)
MARGIN = 1e-6
BACKOFF = 1e-3  # the instantiated alpha is this much below the profile (strict margins)


@dataclass
class Piece:
    """One interval of the family: ``Q(sigma) = sum_i coef[i] sigma^i`` and rate profile
    ``c sigma^2`` (``quadratic``) or ``c``."""

    lo: float
    hi: float
    quadratic: bool
    c: float
    coef: np.ndarray  # (DEGREE + 1, b, b)

    def rate(self, sigma: np.ndarray) -> np.ndarray:
        return self.c * sigma**2 if self.quadratic else np.full_like(sigma, self.c)

    def Q(self, sigma: np.ndarray) -> np.ndarray:
        pw = np.power.outer(sigma, np.arange(len(self.coef)))
        return np.einsum("ki,iab->kab", pw, self.coef)


@dataclass
class Family:
    """An all-n certificate for one version and gains."""

    version: int
    gains: ring.Gains
    r: Fraction
    pieces: list[Piece] = field(default_factory=list)
    seconds: float = 0.0

    def ahat(self) -> tuple[np.ndarray, np.ndarray]:
        """``Ahat(sigma) = A0 + sigma N`` of Version 3 (see module docstring)."""
        r = float(self.r)
        A0 = np.array([[0.0, self.gains.K_Omega / r], [-r, 0.0]])
        N = np.array([[0.0, 0.0], [0.0, -self.gains.K_phi]])
        return A0, N


def _gram_coeffs(G: cp.Expression, d: int, b: int) -> list[cp.Expression]:
    """Coefficients of ``Z_d' G Z_d`` with ``Z_d = [I, sigma I, ..., sigma^d I]``."""
    out = []
    for t in range(2 * d + 1):
        terms = [G[i * b:(i + 1) * b, (t - i) * b:(t - i + 1) * b]
                 for i in range(max(0, t - d), min(d, t) + 1)]
        out.append(sum(terms[1:], terms[0]))
    return out


def _polymul(p: list[cp.Expression], q: list[float]) -> list[cp.Expression]:
    """Product of a matrix polynomial (coefficient list) with a scalar polynomial."""
    out: list[cp.Expression | None] = [None] * (len(p) + len(q) - 1)
    for i, pi in enumerate(p):
        for j, qj in enumerate(q):
            if qj:
                out[i + j] = qj * pi if out[i + j] is None else out[i + j] + qj * pi
    return [o if o is not None else 0 * p[0] for o in out]


def interval_psd(F: list[cp.Expression], lo: float, hi: float, b: int
                 ) -> list[cp.Constraint]:
    """Constraints making the symmetric matrix polynomial ``F`` PSD on ``[lo, hi]``."""
    D = len(F) - 1
    cons: list[cp.Constraint] = []
    if D % 2 == 0:
        d = D // 2
        G0 = cp.Variable(((d + 1) * b, (d + 1) * b), symmetric=True)
        S = _gram_coeffs(G0, d, b)
        cons.append(G0 >> 0)
        if d >= 1:
            G1 = cp.Variable((d * b, d * b), symmetric=True)
            S1 = _polymul(_gram_coeffs(G1, d - 1, b), [-lo * hi, lo + hi, -1.0])
            S = [S[t] + S1[t] for t in range(D + 1)]
            cons.append(G1 >> 0)
    else:
        d = (D - 1) // 2
        G0 = cp.Variable(((d + 1) * b, (d + 1) * b), symmetric=True)
        G1 = cp.Variable(((d + 1) * b, (d + 1) * b), symmetric=True)
        S0 = _polymul(_gram_coeffs(G0, d, b), [-lo, 1.0])
        S1 = _polymul(_gram_coeffs(G1, d, b), [hi, -1.0])
        S = [S0[t] + S1[t] for t in range(D + 1)]
        cons += [G0 >> 0, G1 >> 0]
    cons += [F[t] == S[t] for t in range(D + 1)]
    return cons


def _piece_problem(fam: Family, lo: float, hi: float, quadratic: bool
                   ) -> tuple[cp.Problem, cp.Parameter, list[cp.Expression]]:
    """The SOS feasibility problem of one interval, with the rate ``c`` a parameter."""
    c = cp.Parameter(nonneg=True)
    if fam.version in (1, 2):
        b = 1
        Q = [cp.Variable((1, 1), symmetric=True) for _ in range(DEGREE + 1)]
        K = fam.gains.K_phi
        # -(A'P + PA + 2 alpha P) = 2 q (K sigma^2 - alpha); divided by sigma^2 if quadratic
        if quadratic:
            M = [2 * K * q - 2 * c * q for q in Q]
        else:
            M = _polymul(Q, [0.0, 0.0, 2 * K])
            M = [M[t] - 2 * c * Q[t] if t < len(Q) else M[t] for t in range(len(M))]
        margin = [MARGIN * np.eye(1)] + [0 * np.eye(1)] * (len(M) - 1)
    else:
        b = 2
        A0, N = fam.ahat()
        if quadratic:  # Q(0) must commute with the centre A0: Q0 = q0 diag(1, K_Om / r^2)
            q0 = cp.Variable(nonneg=True)
            Q = [q0 * np.diag([1.0, fam.gains.K_Omega / float(fam.r) ** 2])]
        else:
            Q = [cp.Variable((2, 2), symmetric=True)]
        Q += [cp.Variable((2, 2), symmetric=True) for _ in range(DEGREE)]
        # H = Ahat'Q + Q Ahat, coefficient t: A0'Q_t + Q_t A0 + N'Q_{t-1} + Q_{t-1} N
        H = []
        for t in range(DEGREE + 2):
            h = 0 * np.eye(2)
            if t <= DEGREE:
                h = h + A0.T @ Q[t] + Q[t] @ A0
            if t >= 1:
                h = h + N.T @ Q[t - 1] + Q[t - 1] @ N
            H.append(h)
        if quadratic:  # M = -(H + 2 c sigma Q) = sigma M1; the constant term is 0
            M = [-(H[t] + (2 * c * Q[t - 1] if 1 <= t <= DEGREE + 1 else 0))
                 for t in range(1, DEGREE + 2)]
        else:  # M = -(sigma H + 2 c Q)
            M = [-((H[t - 1] if t >= 1 else 0) + (2 * c * Q[t] if t <= DEGREE else 0))
                 for t in range(DEGREE + 3)]
        margin = [MARGIN * np.eye(2)] + [0 * np.eye(2)] * (len(M) - 1)
    Mm = [M[t] - margin[t] for t in range(len(M))]
    Qm = [Q[0] - np.eye(b)] + Q[1:]
    cons = interval_psd(Mm, lo, hi, b) + interval_psd(Qm, lo, hi, b)
    return cp.Problem(cp.Minimize(0), cons), c, Q


def _coef_value(Q: list[cp.Expression]) -> np.ndarray:
    return np.array([np.atleast_2d(np.asarray(q.value, dtype=float)) for q in Q])


def _bracket(fam: Family, lo: float, hi: float, quadratic: bool) -> float:
    """Upper bracket for ``c`` from the closed-form mode rates (only a bracket)."""
    s = np.linspace(max(lo, 1e-3), hi, 400)
    if fam.version in (1, 2):
        rates = fam.gains.K_phi * s**2
    else:
        rates = ring.v3_mode_rate(s**2, fam.gains)
    return 1.02 * float(np.min(rates / s**2 if quadratic else rates))


def normalized_lmi(fam: Family, pc: Piece, sigma: np.ndarray) -> np.ndarray:
    """The normalised per-mode matrix ``M(sigma)`` that the SOS makes PSD (numpy):
    Versions 1-2 ``2 q (K_phi - c)`` (quadratic) or ``2 q (K_phi sigma^2 - c)``;
    Version 3 ``-(Ahat'Q + Q Ahat + 2 c sigma Q) / sigma`` or ``-(sigma (Ahat'Q + Q Ahat)
    + 2 c Q)``."""
    Q = pc.Q(sigma)
    if fam.version in (1, 2):
        K = fam.gains.K_phi
        fac = (K - pc.c) * np.ones_like(sigma) if pc.quadratic else K * sigma**2 - pc.c
        return 2 * Q * fac[:, None, None]
    A0, N = fam.ahat()
    Ah = A0[None] + sigma[:, None, None] * N[None]
    H = np.transpose(Ah, (0, 2, 1)) @ Q + Q @ Ah
    if pc.quadratic:
        return -(H / sigma[:, None, None] + 2 * pc.c * Q)
    return -(sigma[:, None, None] * H + 2 * pc.c * Q)


def piece_margins(fam: Family, pc: Piece, points: int = 2001) -> tuple[float, float]:
    """Smallest eigenvalues of ``M(sigma)`` and ``Q(sigma)`` on a fine grid of the piece
    (a numeric sanity check of the solver's answer; :mod:`proofs.lyapunov.exact` proves
    it for all ``sigma``)."""
    lo = pc.lo if pc.lo > 0 else pc.hi * 1e-6
    s = np.concatenate([np.geomspace(lo, pc.hi, points), np.linspace(lo, pc.hi, points)])
    M = normalized_lmi(fam, pc, s)
    Q = pc.Q(s)
    return (float(np.min(np.linalg.eigvalsh(0.5 * (M + np.transpose(M, (0, 2, 1)))))),
            float(np.min(np.linalg.eigvalsh(Q))))


def breakpoints(version: int, gains: ring.Gains, pieces: int = 6) -> list[float]:
    """Cover of ``[0, HI_END]``: Versions 1-2 one interval; Version 3 a first interval up
    to 0.7 of the critical-damping mode ``sigma^2 = 4 K_Omega / K_phi^2`` and ``pieces``
    more (the cover is a free design choice; validity never depends on it)."""
    end = float(HI_END)
    if version in (1, 2):
        return [0.0, end]
    su = np.sqrt(4 * gains.K_Omega / gains.K_phi**2)
    first = min(0.7 * su, 0.5 * end)
    return [0.0] + list(np.linspace(first, end, pieces + 1))


def family(version: int, gains: ring.Gains, *, pieces: int = 6, rtol: float = 2e-4
           ) -> Family:
    """Compute the all-n family (one SOS bisection per interval)."""
    t0 = time.perf_counter()
    r = Fraction(float(np.sqrt(gains.K_Omega))).limit_denominator(1000)
    fam = Family(version, gains, r if r > 0 else Fraction(1))
    bps = breakpoints(version, gains, pieces)
    for i in range(len(bps) - 1):
        lo, hi, quad = bps[i], bps[i + 1], i == 0
        prob, c, Q = _piece_problem(fam, lo, hi, quad)
        best: dict[str, np.ndarray | float] = {}

        def feasible(val: float, prob=prob, c=c, Q=Q, best=best, lo=lo, hi=hi,
                     quad=quad) -> bool:
            c.value = val
            if solve(prob, ("CLARABEL",)) is None or Q[-1].value is None:
                return False
            pc = Piece(lo, hi, quad, val, _coef_value(Q))
            m_min, q_min = piece_margins(fam, pc)
            if m_min <= 0 or q_min <= 0:
                return False
            best.update(c=val, coef=pc.coef)
            return True

        cval = bisect(feasible, _bracket(fam, lo, hi, quad), rtol=rtol)
        if "coef" not in best:
            raise RuntimeError(f"no all-n certificate on [{lo}, {hi}]")
        fam.pieces.append(Piece(lo, hi, quad, cval, best["coef"]))
    fam.seconds = time.perf_counter() - t0
    return fam


def instantiate(fam: Family, n: int, *, dense: bool | None = None) -> Certificate:
    """The certificate of the family at team size ``n`` (blocks, and dense if small)."""
    t0 = time.perf_counter()
    version, g = fam.version, fam.gains
    exact = ring.exact_rate(version, n, g)
    k = ring.frequencies(n)
    sig = np.sqrt(ring.mode_m(n, k))
    b = 2 if version in (2, 3) else 1
    Pb = np.zeros((len(k), b, b))
    rates = np.full(len(k), np.inf)
    done = np.zeros(len(k), dtype=bool)
    for pc in fam.pieces:
        sel = (~done) & (sig >= pc.lo) & (sig <= pc.hi)
        if not np.any(sel):
            continue
        Qv = pc.Q(sig[sel])
        if version == 3:
            T = np.stack([sig[sel], np.full(sel.sum(), float(fam.r))], -1)
            Pb[sel] = Qv * T[:, :, None] * T[:, None, :]
        else:
            Pb[sel] = Qv[:, :1, :1] * np.eye(b)
        rates[sel] = pc.rate(sig[sel])
        done |= sel
    if not np.all(done):
        raise RuntimeError("modes outside the certified interval")
    alpha = (1 - BACKOFF) * float(np.min(rates)) if len(k) else float("inf")
    Ab = ring.mode_blocks(version, n, g)
    cert = Certificate(version, n, g, "all-n", alpha, exact, A_blocks=Ab, P_blocks=Pb,
                       info={"pieces": len(fam.pieces), "family_seconds": fam.seconds})
    dim = n * (2 if version == 3 else 1)
    if dense if dense is not None else dim <= 2048:
        cert.A = ring.error_dynamics(version, n, g)
        cert.P = ring.assemble(version, n, Pb) if n > 1 else np.eye(dim)
        cert.basis = ring.subspace_basis(version, n)
    cert.seconds = time.perf_counter() - t0 + fam.seconds
    return cert
