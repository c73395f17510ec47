"""``planner``: one planner + flatness + DFL + unicycle step for n robots.

The compiled step (:func:`compiled_step`, the ``value`` of ``planner_dfl_step_n*`` and
``planner_dfl_step_vs_scalar_n*``) is one step of :func:`encircle_core.kernel.period.advance`,
the block the simulation loop runs between events: the true polar state, the ring, the
compiled period and the unicycle step, robot by robot in numba. The numpy step
(:func:`vector_step`) is :func:`encircle_core.control.controller.control_step` with the
ring of all robots (:func:`~encircle_core.control.ordering.ring_neighbours`) and the exact
unicycle step. Two
per-robot Python loops do the same work:

* :func:`library_loop_step`: the same library functions called robot by robot, as the code
  runs without vectorization;
* :func:`loop_step`: a hand-written scalar transcription with the ``math`` module, the
  fastest plain-Python form of the step.

Records: ``planner_dfl_step_n*`` (compiled, baseline the numpy step),
``planner_dfl_step_vs_scalar_n*`` (compiled, baseline the scalar loop) and
``planner_dfl_step_numpy_n*`` (the numpy step, baseline the library loop), in
robot-steps per second. The compiled step is compiled (or loaded from numba's cache) before
timing. The tests check that all four give the same numbers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from analysis.bench import best_time, record
from encircle_core.control.controller import ControllerState, control_step, init_state
from encircle_core.control.dfl import TrackerGains
from encircle_core.control.exosystems import PlannerGains, phase_rates
from encircle_core.control.geometry import polar_of_pose
from encircle_core.control.ordering import RingNeighbours, ring_neighbours
from encircle_core.control.unicycle import RobotParams, unicycle_step
from encircle_core.kernel.control import pack_params
from encircle_core.kernel.period import advance

NAME = "planner"
GAINS = PlannerGains(version=1, R=0.5, K_rho=0.1, K_phi=0.1, Omega=0.06)
TRACKER = TrackerGains()
ROBOT = RobotParams()
H = 0.05
ZERO = np.zeros(100_000)
PARAMS = pack_params(GAINS, TRACKER, ROBOT, H, 100_000)
AT_ORIGIN = np.zeros((1, 2))


def make_team(n: int, rng: np.random.Generator) -> tuple[np.ndarray, ControllerState]:
    """``n`` robots at random poses 1-2 m from the target, controllers initialised."""
    r = rng.uniform(1.0, 2.0, n)
    a = rng.uniform(-np.pi, np.pi, n)
    pose = np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-np.pi, np.pi, n)], -1)
    polar = polar_of_pose(pose)
    st = init_state(polar, ring_neighbours(polar[:, 2]), np.zeros(n), GAINS, TRACKER)
    return pose, st


def vector_step(pose: np.ndarray, st: ControllerState) -> tuple[np.ndarray, ControllerState]:
    """The vectorized control period for the whole team."""
    out = control_step(st, pose, ring_neighbours(st.phi_r), ZERO[: len(pose)], GAINS, TRACKER,
                       ROBOT, H)
    return unicycle_step(pose, out.v, out.omega, H), out.next_state


def block_buffers(n: int) -> tuple[np.ndarray, ...]:
    """The arrays one step of :func:`~encircle_core.kernel.period.advance` writes its
    record into (pose, polar state, reference, commands, Omega^r of ``n`` robots)."""
    return (np.empty((1, n, 3)), np.empty((1, n, 3)), np.empty((1, n, 2)), np.empty((1, n, 2)),
            np.empty((1, n)))


def compiled_step(pose: np.ndarray, st: ControllerState,
                  out: tuple[np.ndarray, ...] | None = None,
                  ) -> tuple[np.ndarray, ControllerState]:
    """One step of the compiled block (:func:`encircle_core.kernel.period.advance`), the
    target at the origin and a radio that reaches everyone; ``out`` holds preallocated
    record arrays (:func:`block_buffers`)."""
    n = len(pose)
    new_pose = pose.copy()
    new_state = ControllerState(*(np.array(a, dtype=float) for a in st))
    advance(new_pose, np.arange(n), *new_state, ZERO[:n], PARAMS, np.inf, True, AT_ORIGIN,
            True, *(out if out is not None else block_buffers(n)))
    return new_pose, new_state


def library_loop_step(pose: np.ndarray, st: ControllerState) -> tuple[np.ndarray, ControllerState]:
    """The library's step applied to one robot at a time (neighbours from one sort)."""
    n = len(pose)
    two_pi = 2 * math.pi
    wrapped = [p % two_pi for p in st.phi_r.tolist()]
    order = sorted(range(n), key=lambda i: wrapped[i])
    rings = [None] * n
    for k, i in enumerate(order):
        j, m = order[(k + 1) % n], order[k - 1]
        ahead = wrapped[j] - wrapped[i] + (two_pi if k == n - 1 else 0.0)
        behind = wrapped[i] - wrapped[m] + (two_pi if k == 0 else 0.0)
        rings[i] = (j, m, RingNeighbours(np.zeros(1, np.intp), np.zeros(1, np.intp),
                                         np.array([ahead]), np.array([behind])))
    zero = np.zeros(1)
    dphi = [phase_rates(rings[i][2], st.Omega_r[i:i + 1], zero, GAINS)[0] for i in range(n)]
    new_pose = np.empty_like(pose)
    parts = []
    for i in range(n):
        j, m, nb = rings[i]
        sub = ControllerState(*(a[i:i + 1] for a in st))
        out = control_step(sub, pose[i:i + 1], nb, zero, GAINS, TRACKER, ROBOT, H,
                           neighbour_dphi=(dphi[j], dphi[m]))
        new_pose[i] = unicycle_step(pose[i:i + 1], out.v, out.omega, H)[0]
        parts.append(out.next_state)
    return new_pose, ControllerState(*(np.concatenate(c) for c in zip(*parts, strict=True)))


def loop_step(pose: list[list[float]], st: list[list[float]]) -> tuple[list, list]:
    """The same period, robot by robot. ``st`` rows are ``[rho_r, phi_r, Omega_r, xi]``."""
    g, tr, rb, h = GAINS, TRACKER, ROBOT, H
    n = len(pose)
    two_pi = 2 * math.pi
    wrapped = [p[1] % two_pi for p in st]
    order = sorted(range(n), key=lambda i: wrapped[i])
    succ, pred, ahead, behind = [0] * n, [0] * n, [0.0] * n, [0.0] * n
    for k, i in enumerate(order):
        j = order[(k + 1) % n]
        gap = wrapped[j] - wrapped[i] + (two_pi if k == n - 1 else 0.0)
        succ[i], ahead[i] = j, gap
        pred[j], behind[j] = i, gap
    dphi = [g.Omega + g.K_phi * 0.5 * (ahead[i] - behind[i]) for i in range(n)]
    new_pose, new_st = [], []
    for i in range(n):
        rho_r, phi_r, Om, xi = st[i]
        drho = g.K_rho * (g.R - rho_r)
        ddrho = -g.K_rho * drho
        ddphi = g.K_phi * (0.5 * (dphi[succ[i]] + dphi[pred[i]]) - dphi[i])
        c, s = math.cos(phi_r), math.sin(phi_r)
        yd = (rho_r * c, rho_r * s)
        a1, a2 = drho, rho_r * dphi[i]
        dyd = (a1 * c - a2 * s, a1 * s + a2 * c)
        b1 = ddrho - rho_r * dphi[i] ** 2
        b2 = 2 * drho * dphi[i] + rho_r * ddphi
        ddyd = (b1 * c - b2 * s, b1 * s + b2 * c)
        x, y, th = pose[i]
        ct, stn = math.cos(th), math.sin(th)
        u1 = ddyd[0] + tr.Kp * (yd[0] - x) + tr.Kd * (dyd[0] - xi * ct)
        u2 = ddyd[1] + tr.Kp * (yd[1] - y) + tr.Kd * (dyd[1] - xi * stn)
        acc = u1 * ct + u2 * stn
        om = (u2 * ct - u1 * stn) / max(xi, tr.xi_min)
        v = xi
        peak = abs(v) + abs(om) * 0.5 * rb.wheel_base
        if peak > rb.max_wheel_speed:
            v, om = v * rb.max_wheel_speed / peak, om * rb.max_wheel_speed / peak
        half = 0.5 * om * h
        chord = v * h * (math.sin(half) / half if half != 0 else 1.0)
        new_pose.append([x + chord * math.cos(th + half), y + chord * math.sin(th + half),
                         math.remainder(th + om * h, two_pi)])
        new_st.append([g.R + (rho_r - g.R) * math.exp(-g.K_rho * h), phi_r + h * dphi[i], Om,
                       max(v + h * acc, tr.xi_min)])
    return new_pose, new_st


def run(quick: bool = False) -> list[dict[str, Any]]:
    sizes = (10, 1000) if quick else (10, 100, 1000, 10000)
    rng = np.random.default_rng(0)
    out = []
    for n in sizes:
        pose, st = make_team(n, rng)
        buf = block_buffers(n)
        cols = np.arange(n)
        zero = ZERO[:n]
        moving = (pose.copy(), tuple(a.copy() for a in st))  # advanced in place when timed

        def fused(p=moving[0], s=moving[1], b=buf, c=cols, z=zero) -> None:
            advance(p, c, *s, z, PARAMS, np.inf, True, AT_ORIGIN, True, *b)

        t_jit = best_time(fused, repeat=3 if quick else 7)
        t_vec = best_time(lambda p=pose, s=st: vector_step(p, s), repeat=3 if quick else 7)
        lp, ls = pose.tolist(), np.stack(st, -1).tolist()
        t_lib = best_time(lambda p=pose, s=st: library_loop_step(p, s), repeat=1 if quick else 3,
                          min_time=0.01 if quick else 0.1)
        t_loop = best_time(lambda p=lp, s=ls: loop_step(p, s), repeat=2 if quick else 3,
                           min_time=0.02 if quick else 0.1)
        unit = "robot-steps/s"
        out.append(record(f"planner_dfl_step_n{n}", n / t_jit, unit, n / t_vec))
        out.append(record(f"planner_dfl_step_vs_scalar_n{n}", n / t_jit, unit, n / t_loop))
        out.append(record(f"planner_dfl_step_numpy_n{n}", n / t_vec, unit, n / t_lib))
    return out
