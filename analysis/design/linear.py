"""Linear analyses of the loop with python-control: the planner's error dynamics of the
Appendix (``e_phi`` for Versions 1-2, ``(e_Omega, e_phi)`` for Version 3, matrices from
:func:`proofs.lyapunov.ring.error_dynamics`) and the DFL tracker's error (``e'' + K_d e'
+ K_p e = 0`` per axis).

* :func:`planner_system` / :func:`tracker_system`: state-space models (``ct.ss``);
* :func:`pole_map`: their poles, the planner's on the invariant subspace ``1'e = 0``;
* :func:`error_step_response`: step responses of the planner's error to a constant push
  on one robot's phase rate;
* :func:`c2d_vs_implementation`: the planner **as implemented** in
  :mod:`encircle_core.control.exosystems` stepped once from perturbed splay states, its
  transition matrix measured column by column, against ``ct.c2d(sys, dt)`` (zero-order
  hold: ``exp(A dt)``) and against ``ct.sample_system(sys, dt, "euler")`` (``I + A dt``).
  The implementation is explicit Euler, so it matches the Euler map to round-off and
  differs from the ZOH map by ``exp(A dt) - I - A dt = O(dt^2 |A|^2 / 2)``.
"""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from analysis.proof_gains import proof_gains
from encircle_core.control.exosystems import PlannerGains, run_exosystem
from encircle_core.control.geometry import TWO_PI
from encircle_core.control.ordering import ring_neighbours
from encircle_core.errors import ConfigError
from proofs.lyapunov import ring

__all__ = ["c2d_vs_implementation", "error_step_response", "implemented_transition",
           "planner_system", "pole_map", "tracker_system"]


def planner_system(gains: PlannerGains, n: int, *, reduced: bool = False) -> ct.StateSpace:
    """``e' = A e + u`` with ``A`` of the Appendix, outputs the whole error state.

    ``reduced``: restricted to ``1'e = 0`` in the orthonormal real Fourier basis (the
    direction ``1`` is a neutral mode of ``A`` that the planner never excites).
    """
    if n < 2:
        raise ConfigError(f"the planner's error dynamics need n >= 2, not {n}")
    A = ring.error_dynamics(gains.version, n, proof_gains(gains))
    if reduced:
        W = ring.subspace_basis(gains.version, n)
        A = W.T @ A @ W
    k = A.shape[0]
    return ct.ss(A, np.eye(k), np.eye(k), np.zeros((k, k)))


def tracker_system(Kp: float, Kd: float) -> ct.StateSpace:
    """One axis of the DFL's linearized tracking error, ``e'' + K_d e' + K_p e = u``."""
    return ct.ss([[0.0, 1.0], [-Kp, -Kd]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])


def pole_map(gains: PlannerGains, n: int, Kp: float, Kd: float) -> dict[str, NDArray[Any]]:
    """Poles of the planner's phase-error dynamics on ``1'e = 0``, of the radius error
    (Eq. (2): ``-K_rho``) and of the DFL error."""
    return {"planner": np.asarray(ct.poles(planner_system(gains, n, reduced=True))),
            "radius": np.array([-gains.K_rho + 0j]),
            "tracker": np.asarray(ct.poles(tracker_system(Kp, Kd)))}


def error_step_response(gains: PlannerGains, n: int, T: NDArray[np.float64],
                        robot: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Response of ``e_phi`` (rad) to a unit step on robot ``robot``'s phase rate
    (rad/s): returns ``(T, y)`` with ``y`` of shape ``(n, len(T))``.

    The push enters ``phi_robot'``; ``e_phi = (C - I) phi + b`` so it acts on the error
    through the column ``(C - I) e_robot`` (Versions 1-2; Version 3 pushes ``Omega^r``).
    """
    sys = planner_system(gains, n)
    L = ring.circulant_C(n) - np.eye(n)
    push = np.zeros(sys.nstates)
    if gains.version == 3:
        push[robot] = 1.0  # into Omega_robot, i.e. e_Omega
    else:
        push = L[:, robot]
    siso = ct.ss(sys.A, push.reshape(-1, 1), sys.C[-n:], np.zeros((n, 1)))
    resp = ct.step_response(siso, T)
    return np.asarray(resp.time), np.asarray(resp.outputs).reshape(n, -1)


def _error_state(version: int, phi: NDArray[np.float64], Om: NDArray[np.float64],
                 forcing: NDArray[np.float64]) -> NDArray[np.float64]:
    e_phi = ring_neighbours(phi).phase_error
    if version == 3:
        return np.concatenate([Om + forcing - forcing.mean(), e_phi])
    return e_phi


def implemented_transition(gains: PlannerGains, n: int, h: float, *,
                           delta: float = 1e-3,
                           rng: np.random.Generator | None = None) -> NDArray[np.float64]:
    """The planner's one-step error map as implemented, measured.

    From the splay state (``phi_i = 2 pi i / n`` turned by a random offset from ``rng``)
    each robot's phase (and, for Version 3, its ``Omega^r``) is perturbed by ``delta`` in
    turn; :func:`encircle_core.control.exosystems.run_exosystem` steps once and the
    error before and after, read with the implementation's ring
    (:func:`encircle_core.control.ordering.ring_neighbours`), give ``E0`` and ``E1``.
    The map is ``M = E1 E0^+`` (exact: one Euler step is affine in the state, and the
    perturbations span the invariant subspace ``1'e = 0``).
    """
    rng = rng or np.random.default_rng(0)
    base = TWO_PI * np.arange(n) / n + 0.1 * rng.random()
    forcing = np.zeros(n)
    zero = np.zeros(n)

    def err(phi: NDArray[np.float64], Om: NDArray[np.float64]) -> NDArray[np.float64]:
        return _error_state(gains.version, phi, Om, forcing)

    def step(phi0: NDArray[np.float64], Om0: NDArray[np.float64]) -> NDArray[np.float64]:
        out = run_exosystem(phi0, gains, h, 1, forcing=forcing, Omega0=Om0)
        return err(out.phi_r[1], out.Omega_r[1])

    e_base, e_next = err(base, zero), step(base, zero)
    E0, E1 = [], []
    kinds = ("Omega", "phi") if gains.version == 3 else ("phi",)
    for kind in kinds:
        for j in range(n):
            phi0, Om0 = base.copy(), zero.copy()
            (Om0 if kind == "Omega" else phi0)[j] += delta
            E0.append(err(phi0, Om0) - e_base)
            E1.append(step(phi0, Om0) - e_next)
    return np.array(E1).T @ np.linalg.pinv(np.array(E0).T)


def c2d_vs_implementation(gains: PlannerGains, n: int, h: float,
                          h_model: float | None = None) -> dict[str, Any]:
    """Compare the implemented one-step map at ``h`` with python-control's discretizations
    of the Appendix model at ``h_model`` (default ``h``), on ``1'e = 0``.

    Returns
    -------
    dict
        ``euler_error``: ``max |M_impl - (I + A h_model)|`` (round-off when the two agree);
        ``zoh_error``: ``max |M_impl - c2d(sys, h_model).A|``; ``zoh_predicted``:
        ``max |exp(A h) - I - A h|`` (what Euler and ZOH differ by);
        ``agrees``: ``euler_error <= 1e-6 * max(1, |A| h)`` (measured to finite-difference
        accuracy).
    """
    h_model = h if h_model is None else h_model
    sys = planner_system(gains, n)
    W = ring.subspace_basis(gains.version, n)
    M = implemented_transition(gains, n, h)
    A = np.asarray(sys.A)
    Ad_zoh = np.asarray(ct.c2d(sys, h_model, method="zoh").A)
    Ad_eul = np.asarray(ct.sample_system(sys, h_model, method="euler").A)
    red = lambda X: W.T @ X @ W  # noqa: E731 (on the invariant subspace)
    e_eul = float(np.max(np.abs(red(M) - red(Ad_eul))))
    e_zoh = float(np.max(np.abs(red(M) - red(Ad_zoh))))
    pred = float(np.max(np.abs(red(expm(A * h_model) - np.eye(len(A)) - A * h_model))))
    scale = max(1.0, float(np.max(np.abs(A))) * h_model)
    return {"n": n, "version": gains.version, "h": h, "h_model": h_model,
            "euler_error": e_eul, "zoh_error": e_zoh, "zoh_predicted": pred,
            "agrees": e_eul <= 1e-6 * scale}
