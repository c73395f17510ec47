"""The control period, compiled from the pieces of :mod:`~encircle_core.kernel.control`:
Eqs. (2)-(6) with their derivatives, the Cartesian reference of the flatness map, the DFL,
the wheel saturation and the exosystem step, robot by robot. Its numpy reference is
:func:`encircle_core.control.controller.control_step`; :func:`control_step_compiled` takes
the same inputs and returns the same result object, so the simulation loop calls either.

:func:`advance` runs this period and the exact unicycle step for a fixed set of robots
with ideal localization over a block of steps that holds no event: the loop
(:mod:`encircle_core.sim.simulate`) keeps the events, the target's path (passed in, one
row per step) and the recording, and hands over only the stretches between events.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from encircle_core.control.controller import ControllerState, ControlOutput
from encircle_core.control.exosystems import PlannerRates
from encircle_core.control.ordering import RingNeighbours
from encircle_core.kernel.control import (
    P_DECAY,
    P_H,
    P_R,
    PI,
    dfl_saturated,
    planner_rates,
    unicycle_step,
    wrap_angle,
)
from encircle_core.kernel.ring import radio_ring

__all__ = ["advance", "control_step_compiled", "period", "ring_period", "ring_step_compiled"]

# rows of the period's output
V, OMEGA, DRHO, DDRHO, DPHI, DDPHI, DOMEGA, RHO_NEXT, PHI_NEXT, OMEGA_NEXT, XI_NEXT = range(11)
N_OUT = 11
_NONE = np.empty(0)


@njit(cache=True)
def period(rho_r, phi_r, Om, xi, x, y, theta, succ, pred, gap_ahead, gap_behind, d_succ,
           d_pred, forcing, params, out):
    """One control period of ``m`` robots into ``out`` ``(N_OUT, m)``: commands, planner
    rates and the next controller state. ``x, y, theta``: each robot's pose in its target
    frame; the ring ``succ, pred, gap_*``; ``d_succ, d_pred`` the neighbours' broadcast
    rates (empty: this period's own); ``params`` one row per robot."""
    m = rho_r.shape[0]
    planner_rates(rho_r, Om, forcing, succ, pred, gap_ahead, gap_behind, d_succ, d_pred,
                  params, out[DRHO], out[DDRHO], out[DPHI], out[DDPHI], out[DOMEGA])
    for i in range(m):
        p = params[i]
        v, om, xi_next = dfl_saturated(rho_r[i], out[DRHO, i], out[DDRHO, i], phi_r[i],
                                       out[DPHI, i], out[DDPHI, i], x[i], y[i],
                                       np.cos(theta[i]), np.sin(theta[i]), xi[i], p)
        out[V, i] = v
        out[OMEGA, i] = om
        out[RHO_NEXT, i] = p[P_R] + (rho_r[i] - p[P_R]) * p[P_DECAY]
        out[PHI_NEXT, i] = phi_r[i] + p[P_H] * out[DPHI, i]
        out[OMEGA_NEXT, i] = Om[i] + p[P_H] * out[DOMEGA, i]
        out[XI_NEXT, i] = xi_next


def control_step_compiled(state: ControllerState, rel_pose: NDArray[np.float64],
                          nb: RingNeighbours, forcing: NDArray[np.float64],
                          params: NDArray[np.float64],
                          neighbour_dphi: tuple[NDArray[np.float64],
                                                NDArray[np.float64]] | None = None
                          ) -> ControlOutput:
    """:func:`encircle_core.control.controller.control_step` compiled: the same state,
    pose, ring, forcing and broadcast rates, the gains as ``params`` rows
    (:func:`~encircle_core.kernel.control.pack_params`, the period ``h`` among them)."""
    m = len(rel_pose)
    out = np.empty((N_OUT, m))
    d_succ, d_pred = (_NONE, _NONE) if neighbour_dphi is None else neighbour_dphi
    period(*(np.ascontiguousarray(a, dtype=float) for a in state),
           *(np.ascontiguousarray(rel_pose[:, c]) for c in range(3)),
           nb.succ.astype(np.int64), nb.pred.astype(np.int64),
           np.asarray(nb.gap_ahead, dtype=float), np.asarray(nb.gap_behind, dtype=float),
           np.asarray(d_succ, dtype=float), np.asarray(d_pred, dtype=float),
           np.asarray(forcing, dtype=float), params, out)
    rates = PlannerRates(out[DRHO], out[DDRHO], out[DPHI], out[DDPHI], out[DOMEGA])
    nxt = ControllerState(out[RHO_NEXT], out[PHI_NEXT], out[OMEGA_NEXT], out[XI_NEXT])
    return ControlOutput(out[V], out[OMEGA], rates, nxt)


@njit(cache=True)
def ring_period(xw, yw, rho_r, phi_r, Om, xi, x, y, theta, forcing, params, radio_range,
                multihop, out, succ, pred, gap_ahead, gap_behind):
    """The ring from the radio disc (:func:`~encircle_core.kernel.ring.radio_ring`, world
    positions ``xw, yw``) and then :func:`period` with this period's own rates: one call
    for a step of the ideal radio."""
    radio_ring(xw, yw, phi_r, radio_range, multihop, succ, pred, gap_ahead, gap_behind)
    none = np.empty(0)
    period(rho_r, phi_r, Om, xi, x, y, theta, succ, pred, gap_ahead, gap_behind, none, none,
           forcing, params, out)


def ring_step_compiled(state: ControllerState, rel_pose: NDArray[np.float64],
                       positions: NDArray[np.float64], radio_range: float, multihop: bool,
                       forcing: NDArray[np.float64], params: NDArray[np.float64]
                       ) -> ControlOutput:
    """:func:`control_step_compiled` on the ring of the ideal radio among the world
    ``positions (m, 2)`` (what :func:`encircle_core.sim.radio_ideal.radio_neighbours`
    gives), ring and period in one compiled call."""
    m = len(rel_pose)
    out = np.empty((N_OUT, m))
    succ, pred = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    gap_ahead, gap_behind = np.empty(m), np.empty(m)
    ring_period(np.ascontiguousarray(positions[:, 0], dtype=float),
                np.ascontiguousarray(positions[:, 1], dtype=float),
                *(np.ascontiguousarray(a, dtype=float) for a in state),
                *(np.ascontiguousarray(rel_pose[:, c]) for c in range(3)),
                np.asarray(forcing, dtype=float), params, float(radio_range),
                bool(multihop), out, succ, pred, gap_ahead, gap_behind)
    rates = PlannerRates(out[DRHO], out[DDRHO], out[DPHI], out[DDPHI], out[DOMEGA])
    nxt = ControllerState(out[RHO_NEXT], out[PHI_NEXT], out[OMEGA_NEXT], out[XI_NEXT])
    return ControlOutput(out[V], out[OMEGA], rates, nxt)


@njit(cache=True)
def advance(pose, cols, rho_r, phi_r, Om, xi, forcing, params, radio_range, multihop, target,
            move_last, out_pose, out_polar, out_ref, out_cmd, out_Om):
    """Run ``target.shape[0]`` steps of robots ``cols`` with ideal localization, in place.

    Per step ``j``: each robot's true polar state about ``target[j]`` and its pose in the
    target frame (as :func:`~encircle_core.control.geometry.polar_of_pose` and
    :func:`~encircle_core.control.geometry.pose_of_polar`), the ring from the radio disc,
    :func:`period`, then the unicycle step (the last step only if ``move_last``). Row j of
    ``out_*`` holds step j's world pose, polar state, reference (rho^r, phi^r), commands
    and Omega^r of each of ``cols``; ``pose`` and the controller state of ``cols`` end at
    the step after the block. Returns -1, or the step at which a robot reached the target
    (rho^2 < 1e-18), where it stops.
    """
    m = cols.shape[0]
    steps = target.shape[0]
    P = np.empty((m, params.shape[1]))
    f = np.empty(m)
    for a in range(m):
        P[a] = params[cols[a]]
        f[a] = forcing[cols[a]]
    h = P[0, P_H] if m else 0.0
    xw, yw = np.empty(m), np.empty(m)
    x, y, th = np.empty(m), np.empty(m), np.empty(m)
    r, ph, o, q = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    succ, pred = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    ga, gb = np.empty(m), np.empty(m)
    out = np.empty((N_OUT, m))
    none = np.empty(0)
    for j in range(steps):
        tx, ty = target[j, 0], target[j, 1]
        for a in range(m):
            c = cols[a]
            dx = pose[c, 0] - tx
            dy = pose[c, 1] - ty
            if dx * dx + dy * dy < 1e-18:
                return j
            rho = np.hypot(dx, dy)
            phi = np.arctan2(dy, dx)
            gamma = wrap_angle(phi + PI - pose[c, 2])
            out_pose[j, a, 0], out_pose[j, a, 1], out_pose[j, a, 2] = pose[c, 0], pose[c, 1], \
                pose[c, 2]
            out_polar[j, a, 0], out_polar[j, a, 1], out_polar[j, a, 2] = rho, gamma, phi
            x[a] = 0.0 + rho * np.cos(phi)
            y[a] = 0.0 + rho * np.sin(phi)
            th[a] = wrap_angle(phi + PI - gamma)
            xw[a], yw[a] = pose[c, 0], pose[c, 1]
            r[a], ph[a], o[a], q[a] = rho_r[c], phi_r[c], Om[c], xi[c]
        radio_ring(xw, yw, ph, radio_range, multihop, succ, pred, ga, gb)
        period(r, ph, o, q, x, y, th, succ, pred, ga, gb, none, none, f, P, out)
        moves = move_last or j + 1 < steps
        for a in range(m):
            c = cols[a]
            out_ref[j, a, 0], out_ref[j, a, 1] = r[a], ph[a]
            out_cmd[j, a, 0], out_cmd[j, a, 1] = out[V, a], out[OMEGA, a]
            out_Om[j, a] = o[a]
            if moves:
                pose[c, 0], pose[c, 1], pose[c, 2] = unicycle_step(
                    pose[c, 0], pose[c, 1], pose[c, 2], out[V, a], out[OMEGA, a], h)
                rho_r[c] = out[RHO_NEXT, a]
                phi_r[c] = out[PHI_NEXT, a]
                Om[c] = out[OMEGA_NEXT, a]
                xi[c] = out[XI_NEXT, a]
    return -1

