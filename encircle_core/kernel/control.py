"""Compiled (numba) transcription of one control period, robot by robot.

The same arithmetic, in the same order, as the numpy reference
(:mod:`encircle_core.control.exosystems` Eqs. (2)-(6), :mod:`~encircle_core.control.flatness`,
:mod:`~encircle_core.control.dfl`, :mod:`~encircle_core.control.unicycle`), so that the two
agree to rounding: only the transcendental functions (sin, cos, atan2, exp, sqrt) may come
from a different library (LLVM's libm instead of numpy's loops), a few units in the last
place apart. ``exp(-K_rho h)`` of the exact radius flow is computed once by numpy and passed
in, so Eq. (2) is bit for bit the reference.

Gains travel as float rows, one per robot, ``params`` (see :func:`pack_params`), so that
every version of the planner, and robots running their own gains, are one compiled function.
:mod:`~encircle_core.kernel.period` assembles these pieces into the control period.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from encircle_core.control.dfl import TrackerGains
from encircle_core.control.exosystems import PlannerGains
from encircle_core.control.unicycle import RobotParams

PI = np.pi
TWO_PI = 2.0 * np.pi
INV_TWO_PI = 1.0 / TWO_PI

# slots of the parameter array
P_VERSION, P_R, P_KRHO, P_KPHI, P_OMEGA, P_S, P_KOMEGA = 0, 1, 2, 3, 4, 5, 6
P_KP, P_KD, P_XIMIN, P_WHEELBASE, P_MAXWHEEL, P_H, P_DECAY = 7, 8, 9, 10, 11, 12, 13
N_PARAMS = 14


def pack_params(gains: PlannerGains, tracker: TrackerGains, robot: RobotParams, h: float,
                n: int = 1) -> NDArray[np.float64]:
    """The gains, limits and period of ``n`` robots as the kernel's ``(n, N_PARAMS)``
    parameter rows; per-robot planner gains (``(n,)`` arrays of
    :meth:`~encircle_core.control.exosystems.PlannerGains.per_robot`) fill their column.

    Unused gains of the other planner versions are NaN. ``params[:, P_DECAY]`` is
    ``exp(-K_rho h)`` computed by numpy, as :func:`~encircle_core.control.exosystems.
    radius_step` computes it, so Eq. (2) is bit for bit the reference.
    """
    def opt(x: float | NDArray[np.float64] | None) -> float | NDArray[np.float64]:
        return np.nan if x is None else np.asarray(x, dtype=float)

    params = np.empty((n, N_PARAMS))
    columns = (gains.version, gains.R, gains.K_rho, gains.K_phi, opt(gains.Omega),
               opt(gains.s), opt(gains.K_Omega), tracker.Kp, tracker.Kd, tracker.xi_min,
               robot.wheel_base, robot.max_wheel_speed, h, np.exp(-np.asarray(gains.K_rho) * h))
    for slot, value in enumerate(columns):
        params[:, slot] = value
    return params


@njit(cache=True)
def wrap_angle(a: float) -> float:
    """To (-pi, pi], as :func:`encircle_core.control.geometry.wrap_angle`."""
    w = (a + PI) % TWO_PI - PI
    return PI if w == -PI else w


@njit(cache=True)
def polar_rows(pose, out):
    """:func:`encircle_core.control.geometry.polar_of_pose` about the origin of ``pose
    (n, 3)`` into ``out (n, 3)``, row by row (NaN rows give NaN rows)."""
    for i in range(pose.shape[0]):
        x, y = pose[i, 0], pose[i, 1]
        phi = np.arctan2(y, x)
        out[i, 0] = np.hypot(x, y)
        out[i, 1] = wrap_angle(phi + PI - pose[i, 2])
        out[i, 2] = phi


def polar_of_pose_compiled(pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """``polar_of_pose(pose)`` of ``(n, 3)`` poses, compiled (the elementary functions
    LLVM's, see the module notes)."""
    p = np.ascontiguousarray(pose, dtype=float).reshape(-1, 3)
    out = np.empty(p.shape)
    polar_rows(p, out)
    return out


@njit(cache=True)
def _unicycle_rows(pose, v, omega, h, out):
    for i in range(pose.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = unicycle_step(pose[i, 0], pose[i, 1], pose[i, 2],
                                                        v[i], omega[i], h)


def unicycle_step_compiled(pose: NDArray[np.float64], v: NDArray[np.float64],
                           omega: NDArray[np.float64], h: float) -> NDArray[np.float64]:
    """:func:`encircle_core.control.unicycle.unicycle_step` of ``(n, 3)`` poses,
    compiled (the simulation loop's motion with the compiled backend)."""
    p = np.ascontiguousarray(pose, dtype=float).reshape(-1, 3)
    out = np.empty(p.shape)
    _unicycle_rows(p, np.ascontiguousarray(v, dtype=float).reshape(-1),
                   np.ascontiguousarray(omega, dtype=float).reshape(-1), float(h), out)
    return out


@njit(cache=True)
def wrap_2pi(a: float) -> float:
    """To [0, 2 pi), as :func:`encircle_core.control.geometry.wrap_2pi`."""
    w = a - TWO_PI * np.floor(a * INV_TWO_PI)
    if w >= TWO_PI or w < 0.0:
        return 0.0
    return w


@njit(cache=True)
def planner_rates(rho_r, Om, forcing, succ, pred, gap_ahead, gap_behind, d_succ, d_pred,
                  params, drho, ddrho, dphi, ddphi, dOm):
    """Eqs. (2)-(6) and their derivatives for every robot of the ring, into the last five
    arrays (as :func:`encircle_core.control.exosystems.planner_rates`): robot i's gains
    are ``params[i]``; its neighbours' rates are ``d_succ[i], d_pred[i]`` as broadcast, or,
    when those arrays are empty, this call's own rates of its successor and predecessor."""
    m = rho_r.shape[0]
    heard = d_succ.shape[0] == m and m > 0
    for i in range(m):
        p = params[i]
        version = int(p[P_VERSION])
        K_phi = p[P_KPHI]
        e = 0.5 * (gap_ahead[i] - gap_behind[i])
        if version == 1:
            dphi[i] = p[P_OMEGA] + K_phi * e
            dOm[i] = 0.0
        elif version == 2:
            delta = 0.5 * (gap_ahead[i] + gap_behind[i])
            dphi[i] = delta / p[P_S] + K_phi * e
            dOm[i] = 0.0
        else:
            dphi[i] = Om[i] + K_phi * e + forcing[i]
            dOm[i] = p[P_KOMEGA] * e
        d = p[P_KRHO] * (p[P_R] - rho_r[i])
        drho[i] = d
        ddrho[i] = -p[P_KRHO] * d
    for i in range(m):
        p = params[i]
        version = int(p[P_VERSION])
        if heard:
            ds = d_succ[i]
            dp = d_pred[i]
        else:
            ds = dphi[succ[i]]
            dp = dphi[pred[i]]
        dd = p[P_KPHI] * (0.5 * (ds + dp) - dphi[i])
        if version == 2:
            dd = dd + 0.5 * (ds - dp) / p[P_S]
        elif version == 3:
            dd = dd + dOm[i]
        ddphi[i] = dd


@njit(cache=True)
def dfl_saturated(rho, drho, ddrho, phi, dphi, ddphi, x, y, ct, st, xi, params):
    """Cartesian reference, DFL law and wheel saturation for one robot at ``(x, y)`` with
    heading cosine and sine ``ct, st``.

    Returns ``(v, omega, xi_next)``: the saturated commands and the compensator state at
    the next step, ``max(v + h a, xi_min)``.
    """
    c = np.cos(phi)
    s = np.sin(phi)
    a = rho * dphi
    b1 = ddrho - a * dphi
    b2 = 2.0 * drho * dphi + rho * ddphi
    Kp, Kd, xi_min = params[P_KP], params[P_KD], params[P_XIMIN]
    u1 = (b1 * c - b2 * s) + Kp * (rho * c - x) + Kd * ((drho * c - a * s) - xi * ct)
    u2 = (b1 * s + b2 * c) + Kp * (rho * s - y) + Kd * ((drho * s + a * c) - xi * st)
    acc = u1 * ct + u2 * st
    omega = (u2 * ct - u1 * st) / max(xi, xi_min)
    peak = abs(xi) + abs(omega) * (0.5 * params[P_WHEELBASE])
    scale = min(1.0, params[P_MAXWHEEL] / max(peak, 1e-300))
    v = xi * scale
    omega = omega * scale
    return v, omega, max(v + params[P_H] * acc, xi_min)


@njit(cache=True)
def unicycle_step(x, y, theta, v, omega, h):
    """Exact motion over ``h`` for held ``(v, omega)``; heading in [-pi, pi)."""
    half = 0.5 * h * omega
    if half == 0.0:
        chord = h * v
    else:
        chord = h * v * (np.sin(half) / half)
    heading = theta + half
    th = theta + h * omega
    return (x + chord * np.cos(heading), y + chord * np.sin(heading),
            th - TWO_PI * np.floor((th + PI) * INV_TWO_PI))
