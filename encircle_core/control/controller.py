"""The encirclement controller of Fig. 1, one control period for many robots at once.

Planner (exosystem) -> flatness map -> DFL tracker -> wheel saturation. Pure functions on
arrays over robots; the neighbour structure comes from whatever phases each robot hears.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.dfl import TrackerGains, dfl_control, init_xi
from encircle_core.control.exosystems import (
    PlannerGains,
    PlannerRates,
    phase_step,
    planner_rates,
    radius_step,
)
from encircle_core.control.flatness import cartesian_reference, flat_map
from encircle_core.control.geometry import pose_of_polar
from encircle_core.control.ordering import RingNeighbours
from encircle_core.control.unicycle import RobotParams, saturate_wheels

FloatArray = NDArray[np.float64]


class ControllerState(NamedTuple):
    """Per-robot controller state: the exosystem (rho^r, phi^r, Omega^r) and the DFL's xi."""

    rho_r: FloatArray
    phi_r: FloatArray
    Omega_r: FloatArray
    xi: FloatArray


class ControlOutput(NamedTuple):
    """Commands over the coming period and the state for the next one."""

    v: FloatArray
    omega: FloatArray
    rates: PlannerRates
    next_state: ControllerState


def output_of_polar(polar: FloatArray) -> FloatArray:
    """Target-frame pose ``(x, y, theta)`` from ``(rho, gamma, phi)`` (Fig. 2)."""
    return pose_of_polar(polar)


def init_state(
    polar0: FloatArray,
    nb: RingNeighbours,
    forcing: FloatArray,
    gains: PlannerGains,
    tracker: TrackerGains,
) -> ControllerState:
    """Start the exosystems at the measured ``(rho_i^0, phi_i^0)`` (Eqs. 2-6; the paper's
    "initialized at rho_i^0, gamma_i^0" can only mean phi_i^0), ``Omega^r(0) = 0``, and the
    DFL compensator at the reference speed."""
    rho0, phi0 = polar0[:, 0].copy(), polar0[:, 2].copy()
    Omega0 = np.zeros_like(rho0)
    rates = planner_rates(rho0, nb, Omega0, forcing, gains)
    ref = flat_map(rho0, rates.drho, rates.ddrho, phi0, rates.dphi, rates.ddphi)
    return ControllerState(rho0, phi0, Omega0, init_xi(ref.v, tracker))


def control_step(
    state: ControllerState,
    rel_pose: FloatArray,
    nb: RingNeighbours,
    forcing: FloatArray,
    gains: PlannerGains,
    tracker: TrackerGains,
    robot: RobotParams,
    h: float,
    neighbour_dphi: tuple[FloatArray, FloatArray] | None = None,
) -> ControlOutput:
    """One control period, the reference implementation (numpy); its compiled twin is
    :func:`encircle_core.kernel.period.control_step_compiled`, held to it by the tests.

    Parameters
    ----------
    state
        Controller state at step k.
    rel_pose
        ``(n, 3)`` each robot's own estimate of its pose ``(x, y, theta)`` in the
        target-centred frame (:func:`output_of_polar` converts a ``(rho, gamma, phi)``
        estimate).
    nb
        Ring neighbours from the reference phases each robot hears.
    forcing
        ``(n,)`` Version 3 forcing terms xi_i (ignored by Versions 1-2).
    neighbour_dphi
        The successors' and predecessors' reference phase rates, as broadcast; by default
        taken from this call's own rates (see
        :func:`~encircle_core.control.exosystems.planner_rates`).
    """
    rates = planner_rates(state.rho_r, nb, state.Omega_r, forcing, gains, neighbour_dphi)
    ref = cartesian_reference(
        state.rho_r, rates.drho, rates.ddrho, state.phi_r, rates.dphi, rates.ddphi
    )
    a, omega = dfl_control(ref, rel_pose[:, 0], rel_pose[:, 1], rel_pose[:, 2], state.xi,
                           tracker)
    v, omega = saturate_wheels(state.xi, omega, robot)
    xi = np.maximum(v + h * a, tracker.xi_min)
    phi_r, Omega_r = phase_step(state.phi_r, state.Omega_r, rates, h)
    nxt = ControllerState(radius_step(state.rho_r, gains, h), phi_r, Omega_r, xi)
    return ControlOutput(v, omega, rates, nxt)
