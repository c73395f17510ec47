"""Dynamic feedback linearization tracker (Oriolo, De Luca, Vendittelli, 2002).

The unicycle is extended with its forward speed as a state, ``xi = v``, ``xi' = a``. For
the output ``y`` = wheel-centre position, ``y'' = (cos th, -xi sin th; sin th, xi cos th)
(a, omega)``: the decoupling matrix has determinant ``xi``, so with the virtual input
``u = y_d'' + K_p (y_d - y) + K_d (y_d' - y')``

    a = u1 cos(th) + u2 sin(th),      omega = (u2 cos(th) - u1 sin(th)) / xi,

and each axis of the tracking error obeys ``e'' + K_d e' + K_p e = 0`` (global exponential
tracking, rate ``-max Re`` of the roots of ``s^2 + K_d s + K_p``).

Singular set ``xi = 0``. The compensator is initialised at the reference speed and kept in
forward motion, ``xi >= xi_min > 0``: ``xi`` is clamped there after each step (the
acceleration that would push it lower is cut), so ``|omega| <= |u| / xi_min``. The clamp
acts only when the reference itself nearly stops (e.g. Version 3 starting from Omega = 0 at
the splay state) or after a large disturbance; there the tracker degrades to a slow
forward motion instead of dividing by zero. When the wheel speeds saturate the
compensator state is reset to the speed actually applied (anti-windup).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.flatness import CartesianReference
from encircle_core.parameters import Positive, check_fields

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TrackerGains:
    """DFL gains: ``K_p`` (1/s^2), ``K_d`` (1/s), and the floor ``xi_min`` (m/s); the
    field annotations are the scenario's ``tracker`` schema (:mod:`encircle_core.parameters`),
    checked again only when built directly in Python."""

    Kp: Positive = 1.0
    Kd: Positive = 2.0
    xi_min: Positive = 0.005

    def __post_init__(self) -> None:
        check_fields(self, "tracker")

    @property
    def rate(self) -> float:
        """Exponential rate of the linearized error: ``-max Re`` of ``s^2 + Kd s + Kp``."""
        disc = self.Kd**2 - 4.0 * self.Kp
        if disc >= 0:
            return 0.5 * (self.Kd - np.sqrt(disc))
        return 0.5 * self.Kd


def init_xi(v_ref: FloatArray, gains: TrackerGains) -> FloatArray:
    """Initial compensator state: the reference speed, at least ``xi_min``."""
    return np.maximum(v_ref, gains.xi_min)


def dfl_control(
    ref: CartesianReference,
    x: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    xi: FloatArray,
    gains: TrackerGains,
) -> tuple[FloatArray, FloatArray]:
    """Acceleration ``a`` and steering velocity ``omega`` of the DFL law.

    Parameters
    ----------
    ref
        Reference output and its derivatives (:func:`~encircle_core.control.flatness.
        cartesian_reference`).
    x, y
        ``(n,)`` measured wheel-centre position, in the frame of ``ref``.
    theta
        ``(n,)`` measured heading.
    xi
        ``(n,)`` compensator state (forward speed), ``>= xi_min``.
    """
    c, s = np.cos(theta), np.sin(theta)
    u1 = ref.ddx + gains.Kp * (ref.x - x) + gains.Kd * (ref.dx - xi * c)
    u2 = ref.ddy + gains.Kp * (ref.y - y) + gains.Kd * (ref.dy - xi * s)
    a = u1 * c + u2 * s
    omega = (u2 * c - u1 * s) / np.maximum(xi, gains.xi_min)
    return a, omega


def xi_step(xi: FloatArray, a: FloatArray, h: float, gains: TrackerGains) -> FloatArray:
    """Integrate ``xi' = a`` over ``h`` (exact for ``a`` held) and clamp to ``xi_min``."""
    return np.maximum(xi + h * a, gains.xi_min)
