"""The whole ideal-localization loop, compiled: every step of
:func:`encircle_core.sim.simulate.simulate` with ``localization="ideal"`` in one numba call.

Per step, as the numpy reference does it: the target's position (waypoints interpolated
the same way), the join and kidnap events due at this step (a join starts the exosystem at
the robot's true polar state and the DFL's xi at the reference speed on the ring of the
robots then active), each active robot's true ``(rho, gamma, phi)``, the ring from the
radio (:mod:`encircle_core.kernel.ring`), Eqs. (2)-(6), the Cartesian reference, the DFL,
the wheel saturation, the recording (every ``record_every`` steps) and the exact unicycle
step, or in ``reference_only`` mode the robots placed on their references (the flatness
map's ``gamma^r``) and commanded ``v^r, omega^r``.

The Python side does the bookkeeping only: the step at which each event falls (the same
test ``time <= k dt + 1e-9`` as the reference), the ``happened`` list and the arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from encircle_core.errors import SimulationError
from encircle_core.kernel.control import (
    P_DECAY,
    P_H,
    P_R,
    P_XIMIN,
    PI,
    dfl_saturated,
    flat_gamma_omega,
    flat_speed,
    pack_params,
    planner_rates,
    unicycle_step,
    wrap_angle,
)
from encircle_core.kernel.ring import radio_ring
from encircle_core.sim.runfile import empty_arrays

if TYPE_CHECKING:
    from encircle_core.sim.scenario import Scenario

JOIN, KIDNAP = 0, 1


@njit(cache=True)
def target_at(t, wp, home):
    """The target's position at ``t``: ``home`` without waypoints, else the
    piecewise-linear path through ``wp`` rows ``(t, x, y)``, held at both ends."""
    n = wp.shape[0]
    if n == 0:
        return home[0], home[1]
    if t <= wp[0, 0]:
        return wp[0, 1], wp[0, 2]
    for k in range(n - 1):
        t0, x0, y0 = wp[k, 0], wp[k, 1], wp[k, 2]
        t1, x1, y1 = wp[k + 1, 0], wp[k + 1, 1], wp[k + 1, 2]
        if t <= t1:
            w = (t - t0) / (t1 - t0)
            return x0 + w * (x1 - x0), y0 + w * (y1 - y0)
    return wp[n - 1, 1], wp[n - 1, 2]


@njit(cache=True)
def _ring_rates(idx, pose, rho_r, phi_r, Om, forcing, params, radio_range, multihop):
    """Ring and planner rates of the robots ``idx``; returns the rates' five arrays."""
    m = idx.shape[0]
    x = np.empty(m)
    y = np.empty(m)
    ph = np.empty(m)
    rho = np.empty(m)
    om = np.empty(m)
    ring_forcing = np.empty(m)
    for k in range(m):
        c = idx[k]
        x[k] = pose[c, 0]
        y[k] = pose[c, 1]
        ph[k] = phi_r[c]
        rho[k] = rho_r[c]
        om[k] = Om[c]
        ring_forcing[k] = forcing[c]
    succ = np.empty(m, dtype=np.int64)
    pred = np.empty(m, dtype=np.int64)
    gap_ahead = np.empty(m)
    gap_behind = np.empty(m)
    radio_ring(x, y, ph, radio_range, multihop, succ, pred, gap_ahead, gap_behind)
    drho, ddrho, dphi, ddphi, dOm = (np.empty(m), np.empty(m), np.empty(m), np.empty(m),
                                     np.empty(m))
    planner_rates(rho, om, ring_forcing, succ, pred, gap_ahead, gap_behind, params, drho, ddrho,
                  dphi, ddphi, dOm)
    return drho, ddrho, dphi, ddphi, dOm


@njit(cache=True)
def _join(cols, init_pose, pose, active, rho_r, phi_r, Om, xi, forcing, params, tx, ty,
          radio_range, multihop):
    """Robots ``cols`` start: at their initial pose, exosystems at their polar state,
    ``Omega^r = 0``, xi at the reference speed on the ring of all active robots."""
    for c in cols:
        pose[c, 0] = init_pose[c, 0]
        pose[c, 1] = init_pose[c, 1]
        pose[c, 2] = init_pose[c, 2]
        active[c] = True
    for c in cols:
        rho_r[c] = np.hypot(pose[c, 0] - tx, pose[c, 1] - ty)
        phi_r[c] = np.arctan2(pose[c, 1] - ty, pose[c, 0] - tx)
        Om[c] = 0.0
    ring = np.flatnonzero(active)
    drho, _, dphi, _, _ = _ring_rates(ring, pose, rho_r, phi_r, Om, forcing, params, radio_range,
                                      multihop)
    for k in range(ring.shape[0]):
        c = ring[k]
        for j in cols:
            if j == c:
                xi[c] = max(flat_speed(rho_r[c], drho[k], dphi[k]), params[P_XIMIN])


@njit(cache=True)
def ideal_loop(init_pose, starters, forcing, params, radio_range, multihop, reference_only,
               steps, record_every, ev_step, ev_kind, ev_col, wp, home,
               out_pose, out_active, out_target, out_est, out_ref, out_cmd, out_Om):
    """Run ``steps`` control periods into the ``out_*`` arrays (rows every
    ``record_every`` steps). Returns -1, or the step at which a robot reached the target
    (``rho < 1e-9``), where the run stops."""
    N = init_pose.shape[0]
    h = params[P_H]
    R = params[P_R]
    decay = params[P_DECAY]
    pose = np.full((N, 3), np.nan)
    active = np.zeros(N, dtype=np.bool_)
    rho_r = np.zeros(N)
    phi_r = np.zeros(N)
    Om = np.zeros(N)
    xi = np.zeros(N)
    n_ev = ev_step.shape[0]
    e = 0
    one = np.empty(1, dtype=np.int64)
    for k in range(steps + 1):
        t = k * h
        tx, ty = target_at(t, wp, home)
        if k == 0:
            _join(np.flatnonzero(starters), init_pose, pose, active, rho_r, phi_r, Om, xi,
                  forcing, params, tx, ty, radio_range, multihop)
        while e < n_ev and ev_step[e] == k:
            c = ev_col[e]
            if ev_kind[e] == JOIN:
                one[0] = c
                _join(one, init_pose, pose, active, rho_r, phi_r, Om, xi, forcing, params, tx,
                      ty, radio_range, multihop)
            else:
                active[c] = False
                pose[c, 0] = pose[c, 1] = pose[c, 2] = np.nan
            e += 1
        idx = np.flatnonzero(active)
        m = idx.shape[0]
        rho = np.empty(m)
        gamma = np.empty(m)
        phi = np.empty(m)
        for a in range(m):
            c = idx[a]
            dx = pose[c, 0] - tx
            dy = pose[c, 1] - ty
            rho[a] = np.hypot(dx, dy)
            phi[a] = np.arctan2(dy, dx)
            gamma[a] = wrap_angle(phi[a] + PI - pose[c, 2])
            if rho[a] < 1e-9:
                return k
        drho, ddrho, dphi, ddphi, dOm = _ring_rates(idx, pose, rho_r, phi_r, Om, forcing,
                                                    params, radio_range, multihop)
        v = np.empty(m)
        om = np.empty(m)
        xi_next = np.empty(m)
        for a in range(m):
            c = idx[a]
            th = wrap_angle(phi[a] + PI - gamma[a])
            v[a], om[a], xi_next[a] = dfl_saturated(
                rho_r[c], drho[a], ddrho[a], phi_r[c], dphi[a], ddphi[a],
                rho[a] * np.cos(phi[a]), rho[a] * np.sin(phi[a]), np.cos(th), np.sin(th),
                xi[c], params)
            if reference_only:
                g, w = flat_gamma_omega(rho_r[c], drho[a], ddrho[a], dphi[a], ddphi[a])
                pose[c, 0] = tx + rho_r[c] * np.cos(phi_r[c])
                pose[c, 1] = ty + rho_r[c] * np.sin(phi_r[c])
                pose[c, 2] = wrap_angle(phi_r[c] + PI - g)
                dx = pose[c, 0] - tx
                dy = pose[c, 1] - ty
                rho[a] = np.hypot(dx, dy)
                phi[a] = np.arctan2(dy, dx)
                gamma[a] = wrap_angle(phi[a] + PI - pose[c, 2])
                v[a] = flat_speed(rho_r[c], drho[a], dphi[a])
                om[a] = w
        if k % record_every == 0:
            r = k // record_every
            out_pose[r] = pose
            out_active[r] = active
            out_target[r, 0] = tx
            out_target[r, 1] = ty
            for a in range(m):
                c = idx[a]
                out_est[r, c, 0] = rho[a]
                out_est[r, c, 1] = gamma[a]
                out_est[r, c, 2] = phi[a]
                out_ref[r, c, 0] = rho_r[c]
                out_ref[r, c, 1] = wrap_angle(phi_r[c])
                out_cmd[r, c, 0] = v[a]
                out_cmd[r, c, 1] = om[a]
                out_Om[r, c] = Om[c]
        if k == steps:
            break
        for a in range(m):
            c = idx[a]
            if not reference_only:
                pose[c, 0], pose[c, 1], pose[c, 2] = unicycle_step(
                    pose[c, 0], pose[c, 1], pose[c, 2], v[a], om[a], h)
            rho_r[c] = R + (rho_r[c] - R) * decay
            phi_r[c] = phi_r[c] + h * dphi[a]
            Om[c] = Om[c] + h * dOm[a]
            xi[c] = xi_next[a]
    return -1


def event_steps(scenario: Scenario, steps: int) -> list[tuple[int, Any]]:
    """``(step, event)`` for the events that fall within ``steps`` periods, in the
    reference's order: sorted by time, each at the first step ``k`` with
    ``time <= k dt + 1e-9``."""
    dt = scenario.dt
    out = []
    for ev in sorted(scenario.events, key=lambda e: e.time):
        k = max(0, int(np.floor((ev.time - 1e-9) / dt)) - 1)
        while not ev.time <= k * dt + 1e-9:
            k += 1
        if k > steps:
            break
        out.append((k, ev))
    return out


def run_ideal_compiled(scenario: Scenario,
                       T: float) -> tuple[dict[str, NDArray[Any]], list[dict[str, Any]]]:
    """The ideal-localization run of ``scenario`` over ``T`` seconds, compiled.

    Parameters
    ----------
    scenario
        A validated :class:`~encircle_core.sim.scenario.Scenario`.
    T
        Duration (s); ``round(T / dt)`` periods are run.

    Returns
    -------
    arrays, happened
        The arrays of ``run.npz`` (``t, pose, active, target, est_polar, ref, cmd,
        Omega_r``, shapes, dtypes and NaN conventions of the numpy loop) and the events
        that happened, ``{"time", "kind", "robot", "scheduled"}`` each.

    Raises
    ------
    SimulationError
        When a robot reaches the target's position (its polar coordinates are undefined).
    """
    dt = scenario.dt
    steps = int(round(T / dt))
    ids = [r.id for r in scenario.robots]
    col = {rid: k for k, rid in enumerate(ids)}
    N = len(ids)
    forcing = np.array([scenario.planner.xi.get(rid, 0.0) for rid in ids], dtype=float)
    params = pack_params(scenario.planner.gains, scenario.tracker.gains,
                         scenario.robot.params, dt)
    due = event_steps(scenario, steps)
    happened = [{"time": round(k * dt, 9), "kind": ev.kind, "robot": ev.robot,
                 "scheduled": ev.time} for k, ev in due]
    ev_step = np.array([k for k, _ in due], dtype=np.int64)
    ev_kind = np.array([JOIN if ev.kind == "join" else KIDNAP for _, ev in due], dtype=np.int64)
    ev_col = np.array([col[ev.robot] for _, ev in due], dtype=np.int64)
    wps = scenario.target.waypoints or []
    wp = np.array(wps, dtype=float).reshape(len(wps), 3)
    home = np.array(scenario.target.position, dtype=float)
    init_pose = np.array([r.pose for r in scenario.robots], dtype=float)
    starters = np.array([r.active for r in scenario.robots], dtype=np.bool_)
    arrays = empty_arrays(steps, scenario.record_every, dt, N)
    fail = ideal_loop(init_pose, starters, forcing, params, float(scenario.radio.range),
                      bool(scenario.radio.multihop), bool(scenario.reference_only), steps,
                      int(scenario.record_every), ev_step, ev_kind, ev_col, wp, home,
                      arrays["pose"], arrays["active"], arrays["target"], arrays["est_polar"],
                      arrays["ref"], arrays["cmd"], arrays["Omega_r"])
    if fail >= 0:
        raise SimulationError(f"t={fail * dt:.2f} s: a robot reached the target's position; "
                              "its polar coordinates are undefined")
    return arrays, happened
