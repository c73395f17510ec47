"""Compiled (numba) pieces of the laser loop's per-step work around the agents: the
carriers' odometry readings and the dominance log's check of a scan's dominant
hypotheses against the truth.

Each is the arithmetic of its numpy reference in the same order, on float rows:
:func:`odometry_rows` is :func:`~encircle_core.localization.se2.relative_pose_rows` then
:func:`~encircle_core.sim.agent.odometry_readings` on the same standard normal draws;
:func:`dominance_rows` is :func:`~encircle_core.localization.dominance.true_dominates` of
the dominants against the relative poses of the true world poses. Only the elementary
functions (sin, cos, hypot) are LLVM's instead of Python's ``math`` or numpy's; on this
machine they give the same bits (tested).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from encircle_core.kernel.control import wrap_angle

__all__ = ["odometry_rows", "dominance_rows", "odometry_readings_compiled",
           "dominance_flags_compiled"]


@njit(cache=True)
def _relative(ax, ay, at, bx, by, bt):
    """``compose3(inverse3(a), b)``, the pose of b in a's frame, as three floats."""
    c, s = math.cos(at), math.sin(at)
    ix, iy, it = -c * ax - s * ay, s * ax - c * ay, wrap_angle(-at)
    c, s = math.cos(it), math.sin(it)
    return ix + c * bx - s * by, iy + s * bx + c * by, wrap_angle(it + bt)


@njit(cache=True)
def odometry_rows(p0, p1, normals, rel_xy, rel_theta, theta_per_m, bias, dt, out):
    """The odometry readings ``out (C, 3)`` of carriers moving from world poses ``p0 (C,
    3)`` to ``p1 (C, 3)`` over a period ``dt``: the true increment of each row, its noise
    (standard deviations ``rel_xy d`` on x and y, ``rel_theta |dtheta| + theta_per_m d``
    on the heading, ``d`` the distance) from ``normals (C, 3)``, the bias, and the
    reading's round trip through a twist (over ``dt``, then times ``dt``)."""
    for i in range(p0.shape[0]):
        u0, u1, u2 = _relative(p0[i, 0], p0[i, 1], p0[i, 2], p1[i, 0], p1[i, 1], p1[i, 2])
        d = np.hypot(u0, u1)
        sxy = rel_xy * d
        sth = rel_theta * abs(u2) + theta_per_m * d
        if bias != 0:
            u0, u1, u2 = (1.0 + bias) * u0, (1.0 + bias) * u1, (1.0 + bias) * u2
        out[i, 0] = (u0 + sxy * normals[i, 0]) / dt * dt
        out[i, 1] = (u1 + sxy * normals[i, 1]) / dt * dt
        out[i, 2] = (u2 + sth * normals[i, 2]) / dt * dt


@njit(cache=True)
def dominance_rows(world, obs, car, est, tol_xy, tol_theta, ok, has):
    """For each pair ``k``: whether the dominant pose ``est[k]`` is finite (``has``) and
    within ``tol_xy`` [m] and ``tol_theta`` [rad] of carrier ``car[k]``'s true pose in
    observer ``obs[k]``'s frame (``ok``), the rows of ``world (C, 3)``."""
    for k in range(est.shape[0]):
        a, b = obs[k], car[k]
        t0, t1, t2 = _relative(world[a, 0], world[a, 1], world[a, 2],
                               world[b, 0], world[b, 1], world[b, 2])
        e0, e1, e2 = est[k, 0], est[k, 1], est[k, 2]
        finite = np.isfinite(e0) and np.isfinite(e1) and np.isfinite(e2)
        has[k] = finite
        ok[k] = finite and np.hypot(e0 - t0, e1 - t1) <= tol_xy and \
            abs(wrap_angle(e2 - t2)) <= tol_theta


def odometry_readings_compiled(p0: NDArray[np.float64], p1: NDArray[np.float64],
                               normals: NDArray[np.float64], rel_xy: float,
                               rel_theta: float, theta_per_m: float, bias: float,
                               dt: float) -> NDArray[np.float64]:
    """:func:`odometry_rows` on fresh output (float64 C-contiguous ``(C, 3)`` inputs, the
    one signature compiled ahead)."""
    out = np.empty((len(p0), 3))
    odometry_rows(p0, p1, normals, float(rel_xy), float(rel_theta), float(theta_per_m),
                  float(bias), float(dt), out)
    return out


def dominance_flags_compiled(world: NDArray[np.float64], obs: NDArray[np.int64],
                             car: NDArray[np.int64], est: NDArray[np.float64],
                             tol_xy: float, tol_theta: float
                             ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """:func:`dominance_rows` on fresh output: ``(ok, has)``, one per pair."""
    ok = np.empty(len(est), dtype=np.bool_)
    has = np.empty(len(est), dtype=np.bool_)
    dominance_rows(world, obs, car, est, float(tol_xy), float(tol_theta), ok, has)
    return ok, has
