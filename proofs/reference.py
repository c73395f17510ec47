"""The reference phase dynamics of the Appendix with fixed indexing, solved exactly.

Independent of ``encircle_core``: the flows of Eqs. (3), (4), (5)-(6) written as in the
Appendix, ``phi' = Omega 1 + K_phi ((C - I) phi + b)`` (V1),
``phi' = f (D phi + g) + K_phi ((C - I) phi + b)`` (V2, ``f = 1/s``),
``Omega' = K_Omega e_phi``, ``phi' = Omega + K_phi e_phi + xi`` (V3), with robot i's neighbours
fixed to i-1 and i+1 (the ordering of the initial phases). The flows are affine, so they are
solved by the matrix exponential of the augmented (homogeneous) system: no time stepping.

Gaps: ``d_i = phi_{i+1} - phi_i`` (``d_n = phi_1 + 2 pi - phi_n``). The fixed-index model is
the paper's (sorted) planner exactly as long as every gap stays positive; a gap reaching 0 is
a *crossing* (two reference phases meet).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

TWO_PI = 2.0 * np.pi


def ring(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Float ``C``, ``D`` (corrected sign), ``b``, ``g``, ``n >= 1`` (coinciding entries added)."""
    P = np.zeros((n, n))
    P[np.arange(n), (np.arange(n) + 1) % n] += 1.0
    C = 0.5 * (P + P.T)
    D = 0.5 * (P - P.T)
    b = np.zeros(n)
    g = np.zeros(n)
    b[0] -= np.pi
    b[-1] += np.pi
    g[0] += np.pi
    g[-1] += np.pi
    return C, D, b, g


@dataclass(frozen=True)
class Case:
    """One reference-dynamics case (the counterexample form of docs/architecture.md,
    "Contracts")."""

    version: int
    phi0: tuple[float, ...]
    K_phi: float
    Omega: float = 0.0
    s: float = 1.0
    K_Omega: float = 0.0
    xi: tuple[float, ...] | None = None
    Omega0: tuple[float, ...] | None = None

    @property
    def n(self) -> int:
        return len(self.phi0)

    def as_dict(self, t_cross: float | None = None) -> dict:
        """The documented counterexample form."""
        n = self.n
        return {"version": self.version, "n": n,
                "gains": {"K_phi": self.K_phi, "Omega": self.Omega, "s": self.s,
                          "K_Omega": self.K_Omega},
                "xi": list(self.xi) if self.xi is not None else [0.0] * n,
                "phi0": [float(p) for p in self.phi0],
                "Omega0": list(self.Omega0) if self.Omega0 is not None else [0.0] * n,
                "t_cross": t_cross}


def augmented(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """``(A, z0)`` with ``z' = A z``, ``z = (phi, Omega^r, 1)`` (Omega^r only in Version 3)."""
    n = case.n
    C, D, b, g = ring(n)
    L = C - np.eye(n)
    phi0 = np.asarray(case.phi0, float)
    if case.version in (1, 2):
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = case.K_phi * L
        const = case.K_phi * b
        if case.version == 1:
            const = const + case.Omega
        else:
            A[:n, :n] += D / case.s
            const = const + g / case.s
        A[:n, n] = const
        return A, np.concatenate([phi0, [1.0]])
    xi = np.zeros(n) if case.xi is None else np.asarray(case.xi, float)
    Om0 = np.zeros(n) if case.Omega0 is None else np.asarray(case.Omega0, float)
    A = np.zeros((2 * n + 1, 2 * n + 1))
    A[:n, :n] = case.K_phi * L
    A[:n, n:2 * n] = np.eye(n)
    A[:n, 2 * n] = case.K_phi * b + xi
    A[n:2 * n, :n] = case.K_Omega * L
    A[n:2 * n, 2 * n] = case.K_Omega * b
    return A, np.concatenate([phi0, Om0, [1.0]])


def trajectory(case: Case, t_end: float, samples: int = 2001) -> tuple[np.ndarray, np.ndarray]:
    """Exact samples ``(t, z(t))`` of the flow on a uniform grid (``expm`` of one step, powered)."""
    A, z = augmented(case)
    ts = np.linspace(0.0, t_end, samples)
    step = expm(A * (ts[1] - ts[0]))
    out = np.empty((samples, z.size))
    for k in range(samples):
        out[k] = z
        z = step @ z
    return ts, out


def gaps(phi: np.ndarray) -> np.ndarray:
    """Gaps ``d_i = phi_{i+1} - phi_i`` with ``d_n = phi_1 + 2 pi - phi_n`` (last axis)."""
    return np.concatenate([np.diff(phi, axis=-1), phi[..., :1] + TWO_PI - phi[..., -1:]], axis=-1)


def first_crossing(case: Case, t_end: float, samples: int = 4001) -> float | None:
    """First time a gap reaches 0, refined by bisection on the exact flow; ``None`` if none."""
    A, z0 = augmented(case)
    n = case.n
    ts, z = trajectory(case, t_end, samples)
    mg = gaps(z[:, :n]).min(axis=1)
    hit = np.nonzero(mg <= 0.0)[0]
    if hit.size == 0:
        return None
    k = int(hit[0])
    if k == 0:
        return 0.0
    lo, hi = ts[k - 1], ts[k]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if gaps((expm(A * mid) @ z0)[:n]).min() <= 0.0:
            hi = mid
        else:
            lo = mid
    return float(hi)


def min_gap(case: Case, t_end: float, samples: int = 2001) -> tuple[float, float]:
    """``(min over the grid of the smallest gap, time where it occurs)``."""
    ts, z = trajectory(case, t_end, samples)
    mg = gaps(z[:, :case.n]).min(axis=1)
    k = int(np.argmin(mg))
    return float(mg[k]), float(ts[k])


def phase_error(phi: np.ndarray) -> np.ndarray:
    """``e_phi = (C - I) phi + b`` along the last axis."""
    n = phi.shape[-1]
    C, _, b, _ = ring(n)
    return phi @ (C - np.eye(n)).T + b


def sorted_flow(case: Case, t_end: float, h: float = 1e-3) -> dict:
    """The planner as the paper runs it: neighbours re-read from the sorted phases every step.

    Explicit Euler (phases and, in Version 3, each robot's own ``Omega^r``). Returns the final
    sorted gaps, the final phase rates, the smallest gap seen and the final ``max |e_phi|``.
    Independent of ``encircle_core`` (the tests compare the two).
    """
    n = case.n
    phi = np.asarray(case.phi0, float).copy()
    Om = np.zeros(n) if case.Omega0 is None else np.asarray(case.Omega0, float).copy()
    xi = np.zeros(n) if case.xi is None else np.asarray(case.xi, float)
    smallest = np.inf
    rate = np.zeros(n)
    for _ in range(int(round(t_end / h))):
        wrapped = np.mod(phi, TWO_PI)
        order = np.argsort(wrapped, kind="stable")
        s = wrapped[order]
        d = np.empty(n)
        d[:-1] = np.diff(s)
        d[-1] = s[0] + TWO_PI - s[-1]
        ahead = np.empty(n)
        behind = np.empty(n)
        ahead[order] = d
        behind[order] = np.roll(d, 1)
        smallest = min(smallest, float(d.min()))
        e = 0.5 * (ahead - behind)
        if case.version == 1:
            rate = case.Omega + case.K_phi * e
        elif case.version == 2:
            rate = 0.5 * (ahead + behind) / case.s + case.K_phi * e
        else:
            rate = Om + case.K_phi * e + xi
            Om = Om + h * case.K_Omega * e
        phi = phi + h * rate
    wrapped = np.mod(phi, TWO_PI)
    s = np.sort(wrapped)
    d = np.concatenate([np.diff(s), [s[0] + TWO_PI - s[-1]]])
    return {"final_gaps": d, "final_rates": rate, "smallest_gap": smallest,
            "final_max_gap_error": float(np.max(np.abs(d - TWO_PI / n)))}
