"""One fused control period for a team in which everyone hears everyone, compiled: the
ring from one sort, Eqs. (2)-(6), the Cartesian reference, the DFL, the wheel saturation,
the exosystem step and the exact unicycle step
(:func:`~encircle_core.kernel.control.unicycle_step_cs`, which shares the DFL's cosine and
sine of the heading), robot by robot in one pass. The numpy counterpart is
:func:`encircle_core.control.controller.control_step` with
:func:`encircle_core.control.ordering.ring_neighbours` and
:func:`encircle_core.control.unicycle.unicycle_step` (the planner benchmark compares them).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from encircle_core.kernel.control import (
    P_DECAY,
    P_H,
    P_R,
    dfl_saturated,
    planner_rates,
    unicycle_step_cs,
    wrap_2pi,
)
from encircle_core.kernel.ring import sort_ring


@njit(cache=True)
def team_step(pose, state, forcing, params, new_pose, new_state):
    """Advance ``pose`` (n, 3), target-centred, and ``state`` (4, n) rows
    ``rho^r, phi^r, Omega^r, xi`` by one period into ``new_pose`` and ``new_state``."""
    n = pose.shape[0]
    rho_r, phi_r, Om, xi = state[0], state[1], state[2], state[3]
    w = np.empty(n)
    for i in range(n):
        w[i] = wrap_2pi(phi_r[i])
    succ = np.empty(n, dtype=np.int64)
    pred = np.empty(n, dtype=np.int64)
    gap_ahead = np.empty(n)
    gap_behind = np.empty(n)
    sort_ring(np.arange(n), w, succ, pred, gap_ahead, gap_behind)
    drho, ddrho, dphi, ddphi, dOm = np.empty(n), np.empty(n), np.empty(n), np.empty(n), \
        np.empty(n)
    planner_rates(rho_r, Om, forcing, succ, pred, gap_ahead, gap_behind, params, drho, ddrho,
                  dphi, ddphi, dOm)
    h, R, decay = params[P_H], params[P_R], params[P_DECAY]
    for i in range(n):
        ct = np.cos(pose[i, 2])
        st = np.sin(pose[i, 2])
        v, om, xi_next = dfl_saturated(rho_r[i], drho[i], ddrho[i], phi_r[i], dphi[i],
                                       ddphi[i], pose[i, 0], pose[i, 1], ct, st, xi[i], params)
        new_pose[i, 0], new_pose[i, 1], new_pose[i, 2] = unicycle_step_cs(
            pose[i, 0], pose[i, 1], pose[i, 2], ct, st, v, om, h)
        new_state[0, i] = R + (rho_r[i] - R) * decay
        new_state[1, i] = phi_r[i] + h * dphi[i]
        new_state[2, i] = Om[i] + h * dOm[i]
        new_state[3, i] = xi_next
