"""Angles and target-centred polar coordinates (Fig. 2).

A unicycle pose is ``(x, y, theta)`` in the world frame. About a target at ``c`` its polar
coordinates are ``rho`` (distance of the wheel centre from ``c``), ``phi`` (phase of the
line from ``c`` to the robot) and ``gamma`` (angle from the robot's forward axis to the
line joining the robot to ``c``), so that ``theta = phi + pi - gamma``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * np.pi


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to (-pi, pi]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + np.pi, TWO_PI) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def wrap_2pi(a: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to [0, 2 pi)."""
    a = np.asarray(a, dtype=float)
    w = a - TWO_PI * np.floor(a * (1.0 / TWO_PI))
    edge = (w >= TWO_PI) | (w < 0.0)  # round-off next to a multiple of 2 pi
    if edge.any():
        w = np.where(edge, 0.0, w)
    return w


def polar_of_pose(pose: ArrayLike, target: ArrayLike = (0.0, 0.0)) -> NDArray[np.float64]:
    """Target-centred ``(rho, gamma, phi)`` of poses ``(..., 3)``; angles in (-pi, pi].

    Parameters
    ----------
    pose
        ``(..., 3)`` array of ``x, y, theta``.
    target
        ``(..., 2)`` target position, broadcast against ``pose``.

    Returns
    -------
    ``(..., 3)`` array of ``rho, gamma, phi``. ``gamma = phi + pi - theta`` (Fig. 2).
    """
    pose = np.asarray(pose, dtype=float)
    d = pose[..., :2] - np.asarray(target, dtype=float)
    rho = np.hypot(d[..., 0], d[..., 1])
    phi = np.arctan2(d[..., 1], d[..., 0])
    out = np.empty((*rho.shape, 3))  # filled column by column: no np.stack temporaries
    out[..., 0], out[..., 1], out[..., 2] = rho, wrap_angle(phi + np.pi - pose[..., 2]), phi
    return out


def pose_of_polar(polar: ArrayLike, target: ArrayLike = (0.0, 0.0)) -> NDArray[np.float64]:
    """Inverse of :func:`polar_of_pose`: ``(..., 3)`` poses with theta in (-pi, pi]."""
    polar = np.asarray(polar, dtype=float)
    rho, gamma, phi = polar[..., 0], polar[..., 1], polar[..., 2]
    c = np.asarray(target, dtype=float)
    x = c[..., 0] + rho * np.cos(phi)
    y = c[..., 1] + rho * np.sin(phi)
    return np.stack([x, y, wrap_angle(phi + np.pi - gamma)], axis=-1)
