"""Dynamic feedback linearization (Oriolo, De Luca, Vendittelli 2002), Cartesian and polar.

Extended unicycle: ``x' = xi cos th``, ``y' = xi sin th``, ``th' = omega``, ``xi' = a``.
With the output ``y = (x, y)``, ``y'' = A(th, xi) (a, omega)``; with the polar outputs
``(rho, phi)`` (model of :mod:`proofs.kinematics`), ``(rho'', phi'') = f_p + A_p (a, omega)``.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

th, xi, a, om, u1, u2 = sp.symbols("theta xi a omega u1 u2", real=True)
rho, gam = sp.symbols("rho gamma", real=True)
rho_pos = sp.symbols("rho", positive=True)


def cartesian_decoupling() -> dict[str, sp.Expr]:
    """Decoupling matrix of the Cartesian output, its determinant, and the DFL law.

    Returns ``A`` (2x2), ``det``, ``law`` ``(a, omega)`` and ``residual`` ``A law - u``
    (zero wherever ``xi != 0``).
    """
    vel = sp.Matrix([xi * sp.cos(th), xi * sp.sin(th)])
    # y'' = d/dt vel along th' = omega, xi' = a
    acc = vel.diff(xi) * a + vel.diff(th) * om
    A = acc.jacobian([a, om])
    law = sp.Matrix([u1 * sp.cos(th) + u2 * sp.sin(th), (u2 * sp.cos(th) - u1 * sp.sin(th)) / xi])
    residual = sp.simplify(A * law - sp.Matrix([u1, u2]))
    return {"A": A, "det": sp.simplify(A.det()), "law": law, "residual": residual}


def polar_decoupling() -> dict[str, sp.Expr]:
    """Second derivatives of the polar outputs ``(rho, phi)`` of the extended unicycle.

    ``rho' = -xi cos gamma``, ``phi' = xi sin(gamma)/rho``, ``gamma' = xi sin(gamma)/rho - omega``.
    Returns drift ``f`` and decoupling matrix ``A`` with ``(rho'', phi'') = f + A (a, omega)``,
    ``det A`` (``-xi/rho``: singular at ``xi = 0``) and the polar DFL law
    ``(a, omega) = A^{-1} (u - f)`` with its residual.
    """
    r = rho_pos
    state_rates = {r: -xi * sp.cos(gam), gam: xi * sp.sin(gam) / r - om, xi: a}
    y1 = sp.Matrix([-xi * sp.cos(gam), xi * sp.sin(gam) / r])
    acc = sum((y1.diff(s) * rate for s, rate in state_rates.items()), sp.zeros(2, 1))
    acc = sp.expand(acc)
    A = acc.jacobian([a, om])
    f = sp.simplify(acc - A * sp.Matrix([a, om]))
    det = sp.simplify(A.det())
    law = sp.simplify(A.inv() * (sp.Matrix([u1, u2]) - f))
    residual = sp.simplify(f + A * law - sp.Matrix([u1, u2]))
    return {"f": f, "A": sp.simplify(A), "det": det, "law": law, "residual": residual}


def cartesian_law_numeric(u: np.ndarray, theta: np.ndarray, xi_: np.ndarray) -> tuple:
    """The DFL inverse ``(a, omega)`` from the virtual input ``u`` (lambdified sympy law)."""
    law = cartesian_decoupling()["law"]
    fn = sp.lambdify((u1, u2, th, xi), (law[0], law[1]), "numpy")
    return fn(u[..., 0], u[..., 1], theta, xi_)


def _linear_error(kp: float, kd: float, e0: np.ndarray, de0: np.ndarray,
                  ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``e(t), e'(t)`` of ``e'' + K_d e' + K_p e = 0`` (per axis) on the grid ``ts``."""
    M = np.array([[0.0, 1.0], [-kp, -kd]])
    # exp(M t) = e^{s t} (c(t) I + d(t) (M - s I)) with s = tr M / 2 (Cayley-Hamilton, 2 x 2)
    s = -kd / 2.0
    delta = s * s - kp
    r = np.sqrt(abs(delta))
    if delta > 0:
        c, d = np.cosh(r * ts), np.sinh(r * ts) / r
    elif delta < 0:
        c, d = np.cos(r * ts), np.sin(r * ts) / r
    else:
        c, d = np.ones_like(ts), ts.copy()
    F = np.exp(s * ts)[:, None, None] * (c[:, None, None] * np.eye(2)
                                         + d[:, None, None] * (M - s * np.eye(2)))
    st = F @ np.stack([e0, de0])  # (T, 2, axes)
    e, de = st[:, 0, :], st[:, 1, :]
    return e, de


def reversal_singularity(c: float = 0.1, kp: float = 1.0, kd: float = 2.0,
                         laterals: tuple[float, ...] = (1e-2, 1e-3, 1e-4),
                         horizon: float = 3.0, samples: int = 30001) -> dict:
    """A DFL closed loop started at the reference speed that runs into ``xi = 0``.

    Reference: the line ``y_d(t) = (c t, delta)``, speed ``c``. Robot at the origin, heading
    ``pi`` (reversed), ``xi(0) = c`` (the reference speed, as prescribed). While ``xi != 0``
    the law makes the error exactly linear, ``e'' + K_d e' + K_p e = 0`` with ``e(0) = (0,
    delta)``, ``e'(0) = y_d' - y'(0) = (2c, 0)``, so ``y'(t) = y_d' - e'(t)`` is known in closed
    form, ``|xi| = |y'|`` and ``omega = (y'_x u_2 - y'_y u_1)/|y'|^2`` with ``u = y''``.
    For ``delta = 0`` the velocity vanishes at ``t_singular`` (``e'_x = c``): ``xi = 0`` and
    the law is 0/0. For ``delta > 0`` the peak ``|omega|`` grows like ``1/delta``: the tracking
    is not global with bounded inputs.
    """
    ts = np.linspace(0.0, horizon, samples)
    out: dict = {"c": c, "Kp": kp, "Kd": kd, "theta0": float(np.pi), "xi0": c,
                 "pose0": [0.0, 0.0, float(np.pi)], "reference": "y_d(t) = (c t, delta)"}
    e, de = _linear_error(kp, kd, np.zeros(1), np.array([2 * c]), ts)
    k = int(np.argmax(de[:, 0] <= c))
    out["t_singular_delta0"] = float(np.interp(c, de[k - 1:k + 1, 0][::-1], ts[k - 1:k + 1][::-1]))
    peaks = {}
    for delta in laterals:
        e, de = _linear_error(kp, kd, np.array([0.0, delta]), np.array([2 * c, 0.0]), ts)
        yv = np.array([c, 0.0]) - de
        u = kp * e + kd * de  # u = y'' = y_d'' - e'' = K_p e + K_d e'
        om = (yv[:, 0] * u[:, 1] - yv[:, 1] * u[:, 0]) / np.sum(yv**2, axis=1)
        peaks[str(delta)] = {"min_speed": float(np.min(np.hypot(yv[:, 0], yv[:, 1]))),
                             "max_abs_omega": float(np.max(np.abs(om)))}
    out["peaks"] = peaks
    return out
