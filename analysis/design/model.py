"""The closed loop of the first stretch of a scenario, transcribed with casadi.

One control period ``h`` of the loop as implemented in :mod:`encircle_core.control`
(``control_step`` of the controller and ``unicycle_step``), for the n robots active at
t = 0, as a casadi function of the state and of the gains:

* radius exosystem, Eq. (2): exact flow ``rho_{k+1} = R + (rho_k - R) exp(-K_rho h)``;
* phase exosystem, Eq. (3) (Version 1) or Eq. (4) (Version 2): explicit Euler,
  ``phi_{k+1} = phi_k + h phi'_k``, with the neighbour terms of a ring whose order is
  fixed at t = 0 from the initial phases (the Appendix's ``C phi + b``, ``D phi + g``);
* flatness map (Cartesian form, :func:`encircle_core.control.flatness.
  cartesian_reference`) and the DFL tracker of Oriolo et al. (compensator state ``xi``,
  ``xi_{k+1} = v_k + h a_k``);
* unicycle: exact motion for ``(v, omega)`` held over the period.

The tests hold this step to the simulator's control period term by term (commands,
exosystem step, xi and motion to 1e-9 at random states and gains, against both the numpy
and the compiled period), where neither the saturation nor the clamp acts.

Choices (the transcription is the implementation's discrete-time map, not a continuous
model, so that a design at ``h = dt`` predicts what ``encircle simulate`` does):

* **Ring order** is fixed from t = 0 as the initial phases give it. The implementation
  re-sorts the heard phases at every step; the two agree while the order is kept, which
  Version 1 does for ``K_phi h < 1`` and Version 2 for ``K_phi s >= 1`` (``order-v1``,
  ``order-v2`` in ``encircle verify``) - the design enforces those conditions.
* **Wheel saturation** and the **xi clamp** are not modelled: the design constrains the
  wheel speeds ``|v +- omega b / 2| <= max_wheel_speed`` and ``xi >= xi_min`` at every
  step, so along a feasible design neither acts and the smooth model is exact.
* The radio: the team is one ring at t = 0 (checked) and is assumed to stay one; the
  design does not model a robot dropping out of radio range during the transient.
* Scenarios with ``reference_only`` (no tracker in the loop) are rejected.
* Version 3 is not supported (its frequency-agreement state and forcing terms would need
  a different parametrization); the design rejects it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from encircle_core.control.geometry import TWO_PI, polar_of_pose, wrap_2pi
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import Scenario

__all__ = ["DESIGN_GAINS", "OBJECTIVES", "LoopModel", "STATE_NAMES", "build_model", "initial_state"]

#: The decision variables, by their scenario names, in the order of the vector ``p``.
DESIGN_GAINS = ("K_rho", "K_phi", "Kp", "Kd")
#: Per-robot state, in the order of the state vector (robots in ring order).
STATE_NAMES = ("x", "y", "theta", "xi", "rho_r", "phi_r")
NX = len(STATE_NAMES)
#: Per-step data row: time and the target's position and velocity.
NDATA = 5
#: Objectives of :func:`build_model`.
OBJECTIVES = ("itse", "band")
#: Formation errors per robot (as :data:`analysis.design.settle.QUANTITIES`).
NERR = 4
#: Path outputs per robot: right and left wheel speed, turn rate, next xi.
NPATH = 4


@dataclass(frozen=True)
class LoopModel:
    """The transcribed loop of one scenario's first stretch.

    Attributes
    ----------
    step
        ``casadi.Function (x[n*6], p[4], d[5]) -> (x_next, path[n*4], cost)``: one period.
        ``path`` stacks per robot ``v + omega b/2``, ``v - omega b/2``, ``omega`` and
        ``xi_{k+1}``; ``cost`` is the objective's share of the step.
    errors
        ``casadi.Function (x, p, d) -> e[4, n]``: relative radius, spacing, phase-gap
        and angular-speed errors of each robot at a step.
    order
        Column index (in the scenario's ``robots`` list) of each robot, in ring order.
    n, h, R, rate
        Team size, period, radius, expected angular speed.
    """

    step: ca.Function
    errors: ca.Function
    order: NDArray[np.int64]
    n: int
    h: float
    R: float
    rate: float


def _ring_terms(phi: ca.SX, n: int) -> tuple[list[ca.SX], list[ca.SX]]:
    """``phi_bar_i - phi_i`` and ``Delta_i`` with the ring order fixed (Appendix: the
    successor of the last robot is the first one at ``phi + 2 pi``)."""
    e, delta = [], []
    for i in range(n):
        ahead = phi[(i + 1) % n] + (TWO_PI if i == n - 1 else 0.0) - phi[i]
        behind = phi[i] - phi[(i - 1) % n] + (TWO_PI if i == 0 else 0.0)
        e.append(0.5 * (ahead - behind))
        delta.append(0.5 * (ahead + behind))
    return e, delta


def _sinc(z: ca.SX) -> ca.SX:
    return ca.if_else(ca.fabs(z) < 1e-6, 1 - z * z / 6, ca.sin(z) / z)


def _active_team(scenario: Scenario) -> tuple[NDArray[np.int64], float]:
    if scenario.planner.version == 3:
        raise ConfigError("gain design supports planner Versions 1 and 2, not Version 3")
    if scenario.reference_only:
        raise ConfigError("gain design needs the tracker in the loop (the scenario is "
                          "reference_only)")
    cols = np.array([k for k, r in enumerate(scenario.robots) if r.active])
    if len(cols) < 2:
        raise ConfigError("gain design needs at least 2 robots active at t = 0")
    p = scenario.planner
    n = len(cols)
    rate = float(p.Omega) if p.version == 1 else TWO_PI / (n * p.s)
    return cols, rate


def ring_order(scenario: Scenario) -> NDArray[np.int64]:
    """Columns of the robots active at t = 0, counterclockwise from the smallest phase.

    Raises
    ------
    ConfigError
        For Version 3, fewer than 2 robots, or a team that does not all hear each other.
    """
    cols, _ = _active_team(scenario)
    pose0 = np.array([scenario.robots[c].pose for c in cols])
    target = np.array(scenario.target_position(0.0))
    hears = np.linalg.norm(pose0[:, None, :2] - pose0[None, :, :2], axis=-1) <= (
        scenario.radio.range)
    if scenario.radio.multihop:  # the connected component of the first robot
        reach = hears[0].copy()
        for _ in range(len(cols)):
            reach = reach | hears[reach].any(axis=0)
        one_ring = bool(reach.all())
    else:
        one_ring = bool(hears.all())
    if not one_ring:
        raise ConfigError("gain design needs the robots active at t = 0 on one ring (each "
                          "heard by the others at t = 0, within the radio range)")
    phi = wrap_2pi(polar_of_pose(pose0, target)[:, 2])
    return cols[np.argsort(phi, kind="stable")]


def build_model(scenario: Scenario, h: float, objective: str = "band",
                band: float = 0.02) -> LoopModel:
    """The casadi step of the loop at period ``h`` (see the module notes).

    ``objective``: the per-step cost, over the robots and the four relative errors
    ``e_q`` (radius, spacing, phase gap, angular speed): ``"itse"``, ``h t sum e_q^2``;
    ``"band"``, ``h sum e_q^2 / (e_q^2 + band^2)``, a smooth count of the time spent
    outside the band.
    """
    if objective not in OBJECTIVES:
        raise ConfigError(f"unknown design objective {objective!r} (choose from "
                          f"{', '.join(OBJECTIVES)})")
    order = ring_order(scenario)
    _, rate = _active_team(scenario)
    n = len(order)
    pl, rb, tr = scenario.planner, scenario.robot, scenario.tracker
    R, half_b = pl.R, 0.5 * rb.wheel_base
    X = ca.SX.sym("x", NX * n)
    P = ca.SX.sym("p", len(DESIGN_GAINS))
    D = ca.SX.sym("d", NDATA)
    K_rho, K_phi, Kp, Kd = (P[i] for i in range(4))
    t, tx, ty, tvx, tvy = (D[i] for i in range(NDATA))
    S = [[X[NX * i + j] for j in range(NX)] for i in range(n)]
    phi = ca.vertcat(*[s[5] for s in S])
    e, delta = _ring_terms(phi, n)
    if pl.version == 1:
        dphi = [pl.Omega + K_phi * e[i] for i in range(n)]
    else:
        dphi = [delta[i] / pl.s + K_phi * e[i] for i in range(n)]
    d_star = 2 * R * np.sin(np.pi / n)
    nxt, path, errs = [], [], []
    cost = 0
    for i, (x, y, th, xi, rho, ph) in enumerate(S):
        succ, pred = dphi[(i + 1) % n], dphi[(i - 1) % n]
        ddphi = K_phi * (0.5 * (succ + pred) - dphi[i])
        if pl.version == 2:
            ddphi = ddphi + 0.5 * (succ - pred) / pl.s
        drho = K_rho * (R - rho)
        ddrho = -K_rho * drho
        c, s = ca.cos(ph), ca.sin(ph)
        a_ = rho * dphi[i]
        b1 = ddrho - a_ * dphi[i]
        b2 = 2 * drho * dphi[i] + rho * ddphi
        xd, yd = rho * c, rho * s
        dxd, dyd = drho * c - a_ * s, drho * s + a_ * c
        ddxd, ddyd = b1 * c - b2 * s, b1 * s + b2 * c
        rx, ry = x - tx, y - ty
        ct, st = ca.cos(th), ca.sin(th)
        u1 = ddxd + Kp * (xd - rx) + Kd * (dxd - xi * ct)
        u2 = ddyd + Kp * (yd - ry) + Kd * (dyd - xi * st)
        acc = u1 * ct + u2 * st
        omega = (u2 * ct - u1 * st) / xi
        v = xi
        hw = 0.5 * h * omega
        arc = h * v * _sinc(hw)
        nxt += [x + arc * ca.cos(th + hw), y + arc * ca.sin(th + hw), th + h * omega,
                v + h * acc, R + (rho - R) * ca.exp(-K_rho * h), ph + h * dphi[i]]
        path += [v + omega * half_b, v - omega * half_b, omega, v + h * acc]
        # formation errors of the true robots, relative to the expected values
        j = (i + 1) % n
        sx, sy = S[j][0] - tx, S[j][1] - ty
        cg, sg = np.cos(TWO_PI / n), np.sin(TWO_PI / n)
        qx, qy = cg * rx - sg * ry, sg * rx + cg * ry  # robot i turned by 2 pi / n
        r2 = rx * rx + ry * ry
        e_rho = (ca.sqrt(r2) - R) / R
        e_gap = ca.atan2(qx * sy - qy * sx, qx * sx + qy * sy) / (TWO_PI / n)
        w_true = (rx * (v * st - tvy) - ry * (v * ct - tvx)) / r2
        e_w = (w_true - rate) / abs(rate)
        e_d = (ca.sqrt((sx - rx) ** 2 + (sy - ry) ** 2) - d_star) / d_star
        e_i = ca.vertcat(e_rho, e_d, e_gap, e_w)
        errs.append(e_i)
        if objective == "itse":
            cost = cost + h * t * ca.sumsqr(e_i)
        else:
            cost = cost + h * ca.sum1(e_i**2 / (e_i**2 + band**2))
    step = ca.Function("loop_step", [X, P, D], [ca.vertcat(*nxt), ca.vertcat(*path), cost],
                       ["x", "p", "d"], ["x_next", "path", "cost"])
    errors = ca.Function("loop_errors", [X, P, D], [ca.horzcat(*errs)], ["x", "p", "d"],
                         ["e"])
    _ = tr  # xi_min enters as a path bound (optimize.py)
    return LoopModel(step, errors, order, n, float(h), float(R), rate)


def initial_state(scenario: Scenario, model: LoopModel, p: ca.SX | ca.DM) -> ca.SX:
    """The state at t = 0 as the simulator starts it: true poses, exosystems at the
    measured ``(rho, phi)`` (phases unwrapped along the ring), and ``xi`` at the reference
    speed of Eqs. (2)-(4) and the flatness map (a function of the gains ``p``).

    The phases are laid out increasing along the ring from the first robot's, so that the
    fixed-order neighbour terms of :func:`_ring_terms` hold.
    """
    target = np.array(scenario.target_position(0.0))
    pose0 = np.array([scenario.robots[c].pose for c in model.order])
    polar = polar_of_pose(pose0, target)
    phi = wrap_2pi(polar[:, 2])
    rho = polar[:, 0]
    pl = scenario.planner
    n = model.n
    e, delta = _ring_terms(ca.DM(phi), n)
    out = []
    for i in range(n):
        if pl.version == 1:
            dphi = pl.Omega + p[1] * e[i]
        else:
            dphi = delta[i] / pl.s + p[1] * e[i]
        drho = p[0] * (pl.R - rho[i])
        v_ref = ca.sqrt(drho**2 + (rho[i] * dphi) ** 2)
        out += [pose0[i, 0], pose0[i, 1], pose0[i, 2], v_ref, rho[i], phi[i]]
    return ca.vertcat(*out)


def data_rows(scenario: Scenario, h: float, steps: int) -> NDArray[np.float64]:
    """``(NDATA, steps)``: time and the target's position and velocity at each step."""
    t = np.arange(steps) * h
    pos = np.array([scenario.target_position(float(tk)) for tk in t]).reshape(-1, 2)
    nxt = np.array([scenario.target_position(float(tk) + h) for tk in t]).reshape(-1, 2)
    vel = (nxt - pos) / h
    return np.vstack([t, pos.T, vel.T])
