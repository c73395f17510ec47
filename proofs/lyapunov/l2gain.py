"""Robustness to noise on the broadcast phases: an L2-gain bound (bounded-real lemma).

Robot ``i`` hears its neighbours' reference phases as ``phi_j + w_j``; its own phase is
exact. Then ``phi_bar = C (phi + w) + b`` and ``Delta = D (phi + w) + g`` (Appendix), so
with ``e = e_phi`` (and ``e_Omega`` for Version 3):

* Version 1: ``e' = A e + K_phi (C - I) C w``;
* Version 2: ``e' = A e + (C - I)(K_phi C + f D) w``;
* Version 3: ``e_Omega' = K_Omega e_phi + K_Omega C w``,
  ``e_phi' = (C - I) e_Omega + K_phi (C - I) e_phi + K_phi (C - I) C w``.

The output is the phase error ``z = e_phi``. A common-mode ``w`` pushes ``1'e_Omega``
(the agreed frequency drifts) but that direction is unobservable in ``e_phi`` and does
not feed back, so the gain is computed on ``1'e = 0``. The ring symmetry makes the system
block diagonal per frequency, so the gain is the largest block gain (Version 1 in closed
form: ``max_k |cos(2 pi k/n)|``, i.e. 1 for even ``n`` and ``cos(pi/n)`` for odd ``n``).

Bounded-real lemma: ``||G||_inf < gamma`` iff there is ``P > 0`` with
``[[A'P + PA + C'C, PB], [B'P, -gamma^2 I]] <= 0`` (for Hurwitz ``A``).
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from proofs.lyapunov import ring
from proofs.lyapunov.sdp import solve


def noise_input(version: int, n: int, gains: ring.Gains) -> np.ndarray:
    """``B_w``: the noise input matrix of the error dynamics (module docstring)."""
    C, D = ring.circulant_C(n), ring.circulant_D(n)
    L = C - np.eye(n)
    if version == 1:
        return gains.K_phi * L @ C
    if version == 2:
        return L @ (gains.K_phi * C + gains.f * D)
    return np.vstack([gains.K_Omega * C, gains.K_phi * L @ C])


def output_matrix(version: int, n: int) -> np.ndarray:
    """``z = e_phi``."""
    if version == 3:
        return np.hstack([np.zeros((n, n)), np.eye(n)])
    return np.eye(n)


def restricted(version: int, n: int, gains: ring.Gains
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` restricted to ``1'e = 0`` (orthonormal basis ``W``)."""
    W = ring.subspace_basis(version, n)
    A = ring.error_dynamics(version, n, gains)
    return W.T @ A @ W, W.T @ noise_input(version, n, gains), output_matrix(version, n) @ W


def brl_gain(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[float, np.ndarray]:
    """Smallest ``gamma`` of the bounded-real lemma (one SDP); returns ``(gamma, P)``."""
    d, m = B.shape
    P = cp.Variable((d, d), symmetric=True)
    g = cp.Variable(nonneg=True)
    M = cp.bmat([[A.T @ P + P @ A + C.T @ C, P @ B], [B.T @ P, -g * np.eye(m)]])
    prob = cp.Problem(cp.Minimize(g), [P >> 0, 0.5 * (M + M.T) << 0])
    if solve(prob) is None:
        raise RuntimeError("bounded-real lemma SDP failed")
    return float(np.sqrt(g.value)), np.asarray(P.value)


def hinf_sweep(A: np.ndarray, B: np.ndarray, C: np.ndarray, wmax: float = 100.0,
               points: int = 2000) -> tuple[float, float]:
    """``(max_w sigma_max(C (jwI - A)^-1 B), argmax w)`` on a log grid with ``w = 0``."""
    ws = np.concatenate([[0.0], np.geomspace(1e-4, wmax, points)])
    eye = np.eye(A.shape[0])
    best, wbest = 0.0, 0.0
    for w in ws:
        G = C @ np.linalg.solve(1j * w * eye - A, B)
        s = float(np.linalg.norm(G, 2))
        if s > best:
            best, wbest = s, float(w)
    return best, wbest


def v1_gain_closed_form(n: int) -> float:
    """Version 1: each mode is ``-K m cos / (s + K m)``, peak ``|cos theta_k|`` at DC."""
    k = np.arange(1, n)
    return float(np.max(np.abs(np.cos(2 * np.pi * k / n))))


def lowpass_noise(rng: np.random.Generator, tau: np.ndarray, hold: float, steps: int,
                  n: int) -> np.ndarray:
    """First-order low-pass of white noise (standard deviation 3), one time constant
    ``tau`` per sample, stepped every ``hold`` s: ``x_{i+1} = x_i + (hold/tau)(3 w_i - x_i)``
    from a standard normal ``x_0``; shape ``(steps, len(tau), n)``. The Monte Carlo's
    slow inputs, which approach the gain's peak at low frequency."""
    out = np.zeros((steps, len(tau), n))
    x = rng.standard_normal((len(tau), n))
    for i in range(steps):
        x = x + (hold / tau)[:, None] * (rng.standard_normal((len(tau), n)) * 3 - x)
        out[i] = x
    return out


def monte_carlo_gain(version: int, n: int, gains: ring.Gains, rng: np.random.Generator, *,
                     samples: int = 64, horizon: float = 200.0, dt: float = 0.02,
                     hold: float = 0.1) -> dict[str, float]:
    """Empirical ``||z||_2 / ||w||_2`` from simulating the *phases* (Appendix, with ``b``,
    ``g`` and noisy neighbour phases), Heun steps of ``dt``, noise held for ``hold`` s
    (10 Hz broadcasts). Three families of noise: white (i.i.d. per broadcast), random
    low-pass signals (random time constants) and random sinusoids (random frequency and
    spatial pattern); returns the largest ratio of each (lower bounds of the true gain)."""
    C, D = ring.circulant_C(n), ring.circulant_D(n)
    bvec = np.zeros(n)
    bvec[0], bvec[-1] = -np.pi, np.pi
    gvec = np.zeros(n)
    gvec[0], gvec[-1] = np.pi, np.pi
    steps = int(round(horizon / dt))
    per = int(round(hold / dt))
    nb = steps // per + 1
    # one generator per family: the draws of one do not depend on another's size
    white_rng, lowpass_rng, sine_rng = rng.spawn(3)
    white = white_rng.standard_normal((nb, samples, n))
    tau = np.exp(lowpass_rng.uniform(np.log(1.0), np.log(200.0), samples))
    lp = lowpass_noise(lowpass_rng, tau, hold, nb, n)
    t = np.arange(nb) * hold
    om = np.exp(sine_rng.uniform(np.log(1e-2), np.log(3.0), samples))
    pat = sine_rng.standard_normal((samples, n)) + 1j * sine_rng.standard_normal((samples, n))
    sine = (pat[None] * np.exp(1j * om[None, :, None] * t[:, None, None])).real
    out = {}
    for name, W in (("white", white), ("lowpass", lp), ("sinusoid", sine)):
        phi = np.tile(2 * np.pi * np.arange(n) / n, (samples, 1))
        Om = np.zeros((samples, n))

        def rhs(phi, Om, w):
            e = (phi + w) @ C.T + bvec - phi
            if version == 1:
                return gains.Omega + gains.K_phi * e, 0 * Om
            if version == 2:
                return ((phi + w) @ D.T + gvec) / gains.s + gains.K_phi * e, 0 * Om
            return Om + gains.K_phi * e, gains.K_Omega * e

        z2 = np.zeros(samples)
        w2 = np.zeros(samples)
        for k in range(steps):
            w = W[k // per]
            d1, o1 = rhs(phi, Om, w)
            d2, o2 = rhs(phi + dt * d1, Om + dt * o1, w)
            phi = phi + 0.5 * dt * (d1 + d2)
            Om = Om + 0.5 * dt * (o1 + o2)
            z = phi @ C.T + bvec - phi
            z2 += dt * np.sum(z**2, axis=1)
            w2 += dt * np.sum(w**2, axis=1)
        out[name] = float(np.max(np.sqrt(z2 / w2)))
    return out
