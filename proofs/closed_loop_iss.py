"""Peak-to-peak (L-infinity, ISS asymptotic) gains of the sampled loop from localization
errors to the formation error.

Two channels, both linear once the tracker is in its certified set (:mod:`proofs.closed_loop`):

* Planner (Eq. (3), Version 1, Euler at ``h``). Robot ``i`` hears its neighbours' phases
  with errors ``w_{i,succ}, w_{i,pred}`` (the rotation of a neighbour's phase frame into its
  own; zero with a cooperating target). Then ``e_phi,i`` gains ``v_i = (w_{i,succ} +
  w_{i,pred}) / 2`` and the gaps ``d_i = phi_{i+1} - phi_i`` obey exactly
  ``delta_{k+1} = M delta_k + h K_phi (S - I) v_k``, ``delta = d - 2 pi/n``,
  ``M = I + (h K_phi / 2)(S + S^-1 - 2 I)`` (``S`` the cyclic shift), while the ring keeps
  its order. The circulant modes: ``mu_m = 1 - h K_phi (1 - cos(2 pi m/n))`` and
  ``S - I -> exp(2 pi i m/n) - 1``. The peak-to-peak gain from ``v`` (any vector with
  ``|v|_inf <= W``) to ``|delta|_inf`` is the l1 norm of a row of the impulse response
  ``gamma = sum_k sum_j |[h K_phi M^k (S - I)]_{0j}|`` (rows are alike by symmetry),
  computed by the inverse DFT of the mode symbols, truncated at ``K`` steps with the tail
  bounded by ``h K_phi sqrt(n) 2 rho^K / (1 - rho)``, ``rho = max_{m != 0} |mu_m|`` (the
  2-norm of a normal matrix, and ``|X|_inf <= sqrt(n) |X|_2``). For comparison (a wrong
  statement for peak-to-peak, as the tests show) the H-inf norm of the same map, the
  largest mode gain ``|exp(2 pi i m/n) - 1| h K_phi / (1 - |mu_m|)``, which is
  ``1 / sin(pi m/n)`` at ``mu_m > 0`` (:func:`planner_gain`).
* Tracker (one axis of ``z = (e, e')``, ``z_{k+1} = F z_k + (d_p, d_v + h q)``,
  ``F = I + h A``): the true position error answers position inputs through ``F^m_11`` and
  velocity-row inputs through ``F^m_12``; its peak-to-peak gains are ``G_11 = sum_m |F^m_11|``
  and ``G_12 = sum_m |F^m_12|`` (``h G_12 -> 1/K_p`` for a critically damped tracker),
  truncated with the tail bounded through a Lyapunov matrix ``P`` with ``F'PF <= lam P``:
  ``|F^m|_2 <= sqrt(cond P) lam^(m/2)``.

The formation error of the true phases is then at most the reference's plus twice the
largest phase offset of a robot from its reference, ``asin(|e| / rho^r)``.
"""

from __future__ import annotations

import numpy as np


def planner_modes(n: int, K_phi: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``mu_m`` (the sampled planner's mode multipliers) and the symbols of ``S - I``,
    ``m = 0 .. n-1``."""
    m = np.arange(n)
    mu = 1.0 - h * K_phi * (1.0 - np.cos(2 * np.pi * m / n))
    return mu, np.exp(2j * np.pi * m / n) - 1.0


def planner_gain(n: int, K_phi: float, h: float, *, norm: str = "linf",
                 tol: float = 1e-12) -> dict[str, float]:
    """Peak-to-peak gain ``gamma`` of the gap deviations from the heard-phase errors
    (module notes), or with ``norm="hinf"`` the H-infinity norm of the same map (the largest
    mode gain, at frequency 0). Returns ``gamma``, the truncation ``K`` and the tail bound
    (already included in ``gamma``); ``inf`` when a mode is not strictly inside the unit
    disc (``K_phi h`` outside the sampled stability domain)."""
    mu, sym = planner_modes(n, K_phi, h)
    rho = float(np.max(np.abs(mu[1:]))) if n > 1 else 0.0
    g = h * K_phi
    if rho >= 1.0:
        return {"gamma": float("inf"), "K": 0, "tail": float("inf"), "rho": rho}
    if norm == "hinf":
        gains = np.abs(sym[1:]) * g / (1.0 - np.abs(mu[1:]))
        return {"gamma": float(gains.max()), "K": 0, "tail": 0.0, "rho": rho}
    if rho == 0.0:  # every mode but the mean dies in one step
        K = 1
    else:
        K = max(int(np.ceil(np.log(tol * (1 - rho) / (2 * g * np.sqrt(n))) / np.log(rho))) + 1,
                1)
    total = 0.0
    chunk = 4096
    for k0 in range(0, K, chunk):
        k = np.arange(k0, min(K, k0 + chunk))[:, None]
        rows = np.fft.ifft(g * mu[None, :] ** k * sym[None, :], axis=1)  # [M^k (S-I)] row
        total += float(np.abs(rows.real).sum())
    tail = g * np.sqrt(n) * 2 * rho ** K / (1 - rho)
    return {"gamma": total + tail, "K": K, "tail": float(tail), "rho": rho}


def planner_impulse_rows(n: int, K_phi: float, h: float, steps: int) -> np.ndarray:
    """``(steps, n)`` the first row of ``h K_phi M^k (S - I)`` by direct matrix powers (the
    reference the DFT computation is tested against)."""
    S = np.roll(np.eye(n), 1, axis=1)  # (S x)_i = x_{i+1}
    M = np.eye(n) + 0.5 * h * K_phi * (S + S.T - 2 * np.eye(n))
    B = h * K_phi * (S - np.eye(n))
    out = np.empty((steps, n))
    X = B.copy()
    for k in range(steps):
        out[k] = X[0]
        X = M @ X
    return out


def tracker_gains(F: np.ndarray, P: np.ndarray, lam: float, *, tol: float = 1e-12
                  ) -> dict[str, float]:
    """``G_11 = sum_m |F^m_11|`` and ``G_12 = sum_m |F^m_12|`` with a certified tail
    (module notes); ``P`` must satisfy ``F'PF <= lam P`` (checked exactly elsewhere)."""
    w = np.linalg.eigvalsh(0.5 * (P + P.T))
    kappa = float(np.sqrt(w[-1] / w[0]))
    sl = float(np.sqrt(lam))
    K = int(np.ceil(np.log(tol * (1 - sl) / kappa) / np.log(sl))) + 1
    g11 = g12 = 0.0
    X = np.eye(2)
    for _ in range(K):
        g11 += abs(X[0, 0])
        g12 += abs(X[0, 1])
        X = F @ X
    tail = kappa * sl ** K / (1 - sl)
    return {"G11": g11 + tail, "G12": g12 + tail, "K": K, "tail": float(tail)}
