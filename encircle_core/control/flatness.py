"""The flatness map of the polar unicycle (Section 4).

With the polar kinematics (Aicardi et al., 1995; the paper omits the factor v in gamma')

    rho' = -v cos(gamma),   gamma' = v sin(gamma) / rho - omega,   phi' = v sin(gamma) / rho,

``(rho, phi)`` are flat outputs: ``v cos(gamma) = -rho'`` and ``v sin(gamma) = rho phi'``,
so for forward motion (v >= 0)

    v = sqrt(rho'^2 + rho^2 phi'^2),      gamma = atan2(rho phi', -rho'),
    omega = phi' - gamma',                theta = phi + pi - gamma,

with ``gamma' = (M N' - N M') / (M^2 + N^2)``, ``N = rho phi'``, ``M = -rho'``. The map is
singular where v = 0 (the reference stands still): there gamma is undefined.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.geometry import wrap_angle

FloatArray = NDArray[np.float64]


class FlatReference(NamedTuple):
    """Reference state and inputs from the flat outputs."""

    gamma: FloatArray
    v: FloatArray
    omega: FloatArray
    theta: FloatArray


def flat_map(
    rho: FloatArray,
    drho: FloatArray,
    ddrho: FloatArray,
    phi: FloatArray,
    dphi: FloatArray,
    ddphi: FloatArray,
) -> FlatReference:
    """``gamma^r, v^r, omega^r, theta^r`` from ``rho^r, phi^r`` and two derivatives each.

    Where ``v^r = 0`` gamma and omega are undefined; the returned omega is 0 there.
    """
    N = rho * dphi
    M = -drho
    dN = drho * dphi + rho * ddphi
    dM = -ddrho
    v2 = M * M + N * N
    v = np.sqrt(v2)
    gamma = np.arctan2(N, M)
    with np.errstate(invalid="ignore", divide="ignore"):
        dgamma = np.where(v2 > 0.0, (M * dN - N * dM) / v2, 0.0)
    omega = np.where(v2 > 0.0, dphi - dgamma, 0.0)
    return FlatReference(gamma, v, omega, wrap_angle(phi + np.pi - gamma))


class CartesianReference(NamedTuple):
    """The DFL's reference output ``y_d = rho (cos phi, sin phi)`` and two derivatives,
    component by component, in the target-centred frame."""

    x: FloatArray
    y: FloatArray
    dx: FloatArray
    dy: FloatArray
    ddx: FloatArray
    ddy: FloatArray


def cartesian_reference(
    rho: FloatArray,
    drho: FloatArray,
    ddrho: FloatArray,
    phi: FloatArray,
    dphi: FloatArray,
    ddphi: FloatArray,
) -> CartesianReference:
    """``y_d``, ``y_d'``, ``y_d''`` from the flat outputs and their derivatives.

    With ``u = (cos phi, sin phi)`` and ``w = (-sin phi, cos phi)``:
    ``y_d' = rho' u + rho phi' w`` and
    ``y_d'' = (rho'' - rho phi'^2) u + (2 rho' phi' + rho phi'') w``.
    """
    c, s = np.cos(phi), np.sin(phi)
    a = rho * dphi
    b1 = ddrho - a * dphi
    b2 = 2.0 * drho * dphi + rho * ddphi
    return CartesianReference(
        rho * c, rho * s,
        drho * c - a * s, drho * s + a * c,
        b1 * c - b2 * s, b1 * s + b2 * c,
    )
