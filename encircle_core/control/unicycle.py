"""Unicycle kinematics: wheel-speed saturation and exact integration over a control step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from encircle_core.parameters import Positive, check_fields

TWO_PI = 2.0 * np.pi

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class RobotParams:
    """Khepera III-class robot (m, m/s).

    Parameters
    ----------
    wheel_base
        Distance between the wheels.
    max_wheel_speed
        Saturation of each wheel's linear speed.
    body_diameter
        Used to reject robots placed on the target or on each other.

    The field annotations are the scenario's ``robot`` schema (:mod:`encircle_core.parameters`).
    """

    wheel_base: Positive = 0.089
    max_wheel_speed: Positive = 0.3
    body_diameter: Positive = 0.13

    def __post_init__(self) -> None:
        check_fields(self, "robot")


def saturate_wheels(
    v: FloatArray, omega: FloatArray, params: RobotParams
) -> tuple[FloatArray, FloatArray]:
    """Scale ``(v, omega)`` so that both wheel speeds ``v +- omega b / 2`` stay within the
    limit; the curvature ``omega / v`` (hence the path) is kept."""
    half = 0.5 * params.wheel_base
    peak = np.abs(v) + np.abs(omega) * half
    scale = np.minimum(1.0, params.max_wheel_speed / np.maximum(peak, 1e-300))
    return v * scale, omega * scale


def unicycle_step(pose: FloatArray, v: FloatArray, omega: FloatArray, h: float) -> FloatArray:
    """Exact unicycle motion over ``h`` for ``(v, omega)`` held constant.

    The chord of the arc: ``v h sinc(omega h / 2)`` along ``theta + omega h / 2``, which is
    exact for every omega, omega = 0 included. The heading is returned in [-pi, pi).
    """
    half = 0.5 * h * omega
    still = half == 0.0
    chord = h * v * (np.sin(half) / np.where(still, 1.0, half))
    if still.any():
        chord = np.where(still, h * v, chord)
    heading = pose[..., 2] + half
    out = np.empty_like(pose)
    out[..., 0] = pose[..., 0] + chord * np.cos(heading)
    out[..., 1] = pose[..., 1] + chord * np.sin(heading)
    th = pose[..., 2] + h * omega
    out[..., 2] = th - TWO_PI * np.floor((th + np.pi) * (1.0 / TWO_PI))
    return out
