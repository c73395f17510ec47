"""Planar rigid motions (SE(2)) on arrays, for the mutual localizer.

A pose ``q = (x, y, theta)`` of frame B in frame A maps B-coordinates to A-coordinates:
``p_A = (x, y) + R(theta) p_B``. Every function broadcasts over leading dimensions.
Units: m, rad; returned angles are wrapped to (-pi, pi].

:func:`compose` and :func:`inverse` of single poses (shape ``(3,)``) take a scalar path
(``math`` instead of array operations, about 20 times faster; the on-board agent calls them
every control step). It performs the same operations in the same order, so it gives the
array path's numbers (tested). :func:`compose3` and :func:`inverse3` are that path on
tuples of three floats, for callers that keep poses as tuples (no array at all).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.control.geometry import wrap_angle

__all__ = ["Pose3", "compose3", "inverse3", "rot", "compose", "inverse", "transform",
           "relative_pose", "relative_pose_rows", "compose_jacobians", "inverse_jacobian"]


def rot(theta: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices ``(..., 2, 2)`` of the angles ``theta (...)``."""
    t = np.asarray(theta, dtype=float)
    c, s = np.cos(t), np.sin(t)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


Pose3 = tuple[float, float, float]
"""A pose ``(x, y, theta)`` as three Python floats."""


def _wrap(a: float) -> float:
    w = (a + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


def compose3(a: Pose3, b: Pose3) -> Pose3:
    """:func:`compose` of two poses given as tuples of floats (the same numbers)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    c, s = math.cos(a2), math.sin(a2)
    return (a0 + c * b0 - s * b1, a1 + s * b0 + c * b1, _wrap(a2 + b2))


def inverse3(a: Pose3) -> Pose3:
    """:func:`inverse` of a pose given as a tuple of floats (the same numbers)."""
    a0, a1, a2 = a
    c, s = math.cos(a2), math.sin(a2)
    return (-c * a0 - s * a1, s * a0 - c * a1, _wrap(-a2))


def compose(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """``a (+) b``: the pose of C in A, from B in A (``a``) and C in B (``b``), ``(..., 3)``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape == (3,) and b.shape == (3,):
        return np.array(compose3(a.tolist(), b.tolist()))
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    return np.stack([x, y, wrap_angle(a[..., 2] + b[..., 2])], -1)


def inverse(a: ArrayLike) -> NDArray[np.float64]:
    """``(-) a``: the pose of A in B from the pose of B in A, ``(..., 3)``."""
    a = np.asarray(a, dtype=float)
    if a.shape == (3,):
        return np.array(inverse3(a.tolist()))
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -c * a[..., 0] - s * a[..., 1]
    y = s * a[..., 0] - c * a[..., 1]
    return np.stack([x, y, wrap_angle(-a[..., 2])], -1)


def transform(q: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Points ``(..., 2)`` given in frame B mapped into frame A by the pose ``q`` of B in A."""
    q, p = np.asarray(q, dtype=float), np.asarray(points, dtype=float)
    c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
    return np.stack([q[..., 0] + c * p[..., 0] - s * p[..., 1],
                     q[..., 1] + s * p[..., 0] + c * p[..., 1]], -1)


def relative_pose(world_i: ArrayLike, world_j: ArrayLike) -> NDArray[np.float64]:
    """Pose of robot j in robot i's frame from their world poses, ``(..., 3)``."""
    return compose(inverse(world_i), world_j)


def relative_pose_rows(world_i: ArrayLike, world_j: ArrayLike) -> NDArray[np.float64]:
    """:func:`relative_pose` of ``(n, 3)`` rows, row by row on floats: the same numbers,
    faster for the few rows of a team (no array temporaries); lists of rows are read as
    they are."""
    a = world_i if isinstance(world_i, list) else \
        np.asarray(world_i, dtype=float).reshape(-1, 3).tolist()
    b = world_j if isinstance(world_j, list) else \
        np.asarray(world_j, dtype=float).reshape(-1, 3).tolist()
    return np.array([compose3(inverse3(p), q) for p, q in zip(a, b, strict=True)],
                    dtype=float).reshape(-1, 3)


def compose_jacobians(a: ArrayLike, b: ArrayLike
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Jacobians ``(..., 3, 3)`` of ``compose(a, b)`` with respect to ``a`` and to ``b``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    shape = np.broadcast_shapes(a.shape, b.shape)[:-1]
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    ja = np.broadcast_to(np.eye(3), (*shape, 3, 3)).copy()
    ja[..., 0, 2] = -s * b[..., 0] - c * b[..., 1]
    ja[..., 1, 2] = c * b[..., 0] - s * b[..., 1]
    jb = np.broadcast_to(np.eye(3), (*shape, 3, 3)).copy()
    jb[..., :2, :2] = rot(a[..., 2])
    return ja, jb


def inverse_jacobian(a: ArrayLike) -> NDArray[np.float64]:
    """Jacobian ``(..., 3, 3)`` of ``inverse(a)`` with respect to ``a``."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    j = np.zeros((*a.shape[:-1], 3, 3))
    j[..., 0, 0], j[..., 0, 1] = -c, -s
    j[..., 1, 0], j[..., 1, 1] = s, -c
    j[..., 0, 2] = s * a[..., 0] - c * a[..., 1]
    j[..., 1, 2] = c * a[..., 0] + s * a[..., 1]
    j[..., 2, 2] = -1.0
    return j
