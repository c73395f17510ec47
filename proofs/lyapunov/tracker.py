"""The DFL tracker and the cascade planner -> tracker.

After dynamic feedback linearization (Oriolo et al., 2002) the tracking error of each
flat output obeys ``e'' + Kd e' + Kp e = 0`` (docs/architecture.md, "The simulation
loop"): per axis the companion matrix ``A_t = [[0, 1], [-Kp, -Kd]]``, rate ``-max Re``
of the roots of ``s^2 + Kd s + Kp``.

Cascade. With the full feedforward ``u = y_d'' + ...`` the tracker's error does not see
the planner at all (block-diagonal cascade, rate ``min(alpha_p, alpha_t)``). Without the
acceleration feedforward the tangential (arc-length) error ``e_t = R (phi^r - phi)`` is
forced by the reference's arc acceleration: ``e_t'' + Kd e_t' + Kp e_t = R phi^r''`` with,
for Version 1 (Eq. (3)), ``phi^r'' = K_phi e_phi' = K_phi A_p e_phi`` (linearised on the
circle of radius ``R``). :func:`compose` builds the certificate of the cascade from the two
certificates: ``P = diag(tau P_p, P_t)`` with ``tau >= ||P_t G||^2 / (eps_p eps_t)``, where
``-eps`` bound the two LMIs at the common rate.
"""

from __future__ import annotations

import numpy as np

from proofs.lyapunov import ring
from proofs.lyapunov.sdp import max_decay_certificate


def dfl_error_matrix(Kp: float, Kd: float, axes: int = 1) -> np.ndarray:
    """``kron(I_axes, [[0, 1], [-Kp, -Kd]])`` (state ``(e, e')`` per axis)."""
    return np.kron(np.eye(axes), np.array([[0.0, 1.0], [-Kp, -Kd]]))


def dfl_exact_rate(Kp: float, Kd: float) -> float:
    """``-max Re`` of the roots of ``s^2 + Kd s + Kp``."""
    return -float(np.max(np.roots([1.0, Kd, Kp]).real))


def tracker_certificate(Kp: float, Kd: float) -> tuple[float, np.ndarray]:
    """Largest certified decay rate and ``P`` for one axis (SDP; two axes: ``I_2 (x) P``)."""
    alpha, P, _ = max_decay_certificate(dfl_error_matrix(Kp, Kd))
    return alpha, P


def cascade_v1(n: int, gains: ring.Gains, Kp: float, Kd: float, R: float,
               feedforward: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A_p, A_t, G, A)`` of the Version 1 planner (on ``1'e = 0``) feeding the
    tangential tracker of every robot (state ``(e_t,i, e_t,i')`` interleaved)."""
    U = ring.subspace_basis(1, n)
    A_full = ring.error_dynamics(1, n, gains)
    Ap = U.T @ A_full @ U
    At = dfl_error_matrix(Kp, Kd, axes=n)
    G = np.zeros((2 * n, n - 1))
    if not feedforward:  # e_t'' gets R phi^r'' = R K_phi A e_phi (velocity rows)
        G[1::2, :] = R * gains.K_phi * (A_full @ U)
    A = np.block([[Ap, np.zeros((n - 1, 2 * n))], [G, At]])
    return Ap, At, G, A


def compose(Ap: np.ndarray, Pp: np.ndarray, At: np.ndarray, Pt: np.ndarray,
            G: np.ndarray, alpha: float) -> np.ndarray:
    """Certificate of the cascade ``x_p' = A_p x_p``, ``x_t' = A_t x_t + G x_p`` at rate
    ``alpha`` below both blocks' certified rates: ``P = diag(tau P_p, P_t)``."""
    Lp = Ap.T @ Pp + Pp @ Ap + 2 * alpha * Pp
    Lt = At.T @ Pt + Pt @ At + 2 * alpha * Pt
    eps_p = -float(np.linalg.eigvalsh(0.5 * (Lp + Lp.T))[-1])
    eps_t = -float(np.linalg.eigvalsh(0.5 * (Lt + Lt.T))[-1])
    if eps_p <= 0 or eps_t <= 0:
        raise ValueError("alpha is not below both certified rates")
    coup = float(np.linalg.norm(Pt @ G, 2)) ** 2
    tau = max(1.0, 2.0 * coup / (eps_p * eps_t))
    Z = np.zeros((Pp.shape[0], Pt.shape[0]))
    return np.block([[tau * Pp, Z], [Z.T, Pt]])
