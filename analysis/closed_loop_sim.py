"""Simulator runs and measurements for the closed-loop claims
(:mod:`analysis.claims_closed_loop`).

* :func:`tracker_trial`: ``encircle_core``'s controller (planner, flatness map, DFL, wheel
  saturation) and unicycle for a few robots started at given tracking errors (the scenario
  loop always starts a robot on its reference).
* :class:`InjectedLocalization`: the ideal strategy with deterministic, constant errors:
  robot ``a`` hears every neighbour's phase rotated by ``w_phase[a]`` (the channel of the
  silent target's frame rotations) and believes its position ``w_pose[a]`` metres ahead of
  the truth along the circle's tangent. Run by the scenario loop of
  :mod:`encircle_core.sim.simulate` (``run_strategy``, which takes any strategy).
* :func:`loop_measurements`: per recorded step, the true and the reference formation errors,
  the controller's and the true tracking errors ``z = (e, e')`` (the velocity from the
  commanded speed, which is the DFL's ``xi`` while no wheel saturates), the localization
  errors and whether a wheel saturated.

Choices: the formation error is ``max_i |d_i - 2 pi/n|`` in radians over the gaps of the
sorted phases (true phases about the target, or the reference phases); a robot counts when
it is active and has a reference; runs are ``paper-fig4`` up to 200 s (n = 3, before the
join), recorded at every control step.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.geometry import polar_of_pose, wrap_angle
from encircle_core.sim.strategies import Belief, IdealLocalization, World

SCENARIO = "paper-fig4"
EPS_RHO, EPS_PHI = 0.05, 0.1
ROA_SECONDS = 20.0
HORIZON = 200.0
#: the one laser run the simulator claims share (closed-loop-local needs the kidnap window
#: up to 420 s; the loop is causal, so its first 200 s are those of a 200 s run)
LASER_DURATION = 420.0


@lru_cache(maxsize=2)
def _scenario(name: str = SCENARIO) -> Any:
    from encircle_core.sim.scenario import load_scenario

    return load_scenario(name)


def boundary_states(P: np.ndarray, c: float, count: int) -> np.ndarray:
    """``count`` deterministic tracking errors ``(e_x, e_y, e'_x, e'_y)`` with ``V = c``:
    angle ``beta`` in the plane whitened by ``P`` (position vs velocity), the position and
    velocity errors along spatial directions that turn with the index."""
    L = np.linalg.cholesky(np.linalg.inv(P))
    out = np.empty((count, 4))
    for j in range(count):
        beta = np.pi * j / count * 2.0
        pq = L @ np.array([np.cos(beta), np.sin(beta)])
        psi = 2.0 * np.pi * 5 * j / count
        psi_v = psi + (0.5 * np.pi if j % 2 else 0.0)
        z = np.array([pq[0] * np.cos(psi), pq[0] * np.sin(psi),
                      pq[1] * np.cos(psi_v), pq[1] * np.sin(psi_v)])
        out[j] = z * np.sqrt(c / quad(P, z[None])[0])
    return out


def quad(P: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``V = z'(P (x) I_2) z`` for rows ``z = (e_x, e_y, e'_x, e'_y)``."""
    e, d = z[..., :2], z[..., 2:]
    return (P[0, 0] * np.sum(e * e, -1) + 2 * P[0, 1] * np.sum(e * d, -1)
            + P[1, 1] * np.sum(d * d, -1))


def tracker_trial(z0: np.ndarray, seconds: float = ROA_SECONDS, *, v_max: float | None = None,
                  Kd: float | None = None) -> dict[str, np.ndarray]:
    """Run ``encircle_core``'s controller (planner, flatness, DFL, saturation) and unicycle
    for ``len(z0)`` robots whose tracking errors start at ``z0`` (rows ``(e, e')``), the
    reference at the edge of the class: ``rho^r = R + 0.9 eps_rho``, phases off the splay
    state by ``0.1 eps_phi`` per robot. ``v_max``/``Kd`` replace the robot's wheel limit or
    the tracker gain (to break an assumption). Returns the errors ``z`` (steps+1, n, 4),
    whether a wheel saturated or ``xi`` was clamped at each step, and the peak wheel speed.
    """
    from encircle_core.control.controller import ControllerState, control_step
    from encircle_core.control.dfl import TrackerGains
    from encircle_core.control.exosystems import planner_rates
    from encircle_core.control.flatness import cartesian_reference
    from encircle_core.control.ordering import ring_neighbours
    from encircle_core.control.unicycle import RobotParams, unicycle_step

    sc = _scenario()
    gains = sc.planner.gains
    tr = sc.tracker.gains if Kd is None else TrackerGains(sc.tracker.Kp, Kd, sc.tracker.xi_min)
    rp = sc.robot.params
    robot = rp if v_max is None else RobotParams(rp.wheel_base, v_max, rp.body_diameter)
    n, h = len(z0), sc.dt
    steps = int(round(seconds / h))
    rho = np.full(n, gains.R + 0.9 * EPS_RHO)
    phi = 2 * np.pi * np.arange(n) / n + 0.1 * EPS_PHI * (np.arange(n) % 3 - 1)
    Om, forcing = np.zeros(n), np.zeros(n)

    def reference(rho: np.ndarray, phi: np.ndarray) -> tuple[Any, Any]:
        nb = ring_neighbours(phi)
        r = planner_rates(rho, nb, Om, forcing, gains)
        return nb, cartesian_reference(rho, r.drho, r.ddrho, phi, r.dphi, r.ddphi)

    nb, ref = reference(rho, phi)
    y = np.stack([ref.x, ref.y], -1) + z0[:, :2]
    w = np.stack([ref.dx, ref.dy], -1) + z0[:, 2:]
    pose = np.column_stack([y, np.arctan2(w[:, 1], w[:, 0])])
    state = ControllerState(rho, phi, Om, np.hypot(w[:, 0], w[:, 1]))
    z = np.empty((steps + 1, n, 4))
    sat = np.zeros((steps + 1, n), dtype=bool)
    clamp = np.zeros_like(sat)
    peak = np.zeros((steps + 1, n))
    for k in range(steps + 1):
        nb, ref = reference(state.rho_r, state.phi_r)
        th = pose[:, 2]
        z[k] = np.column_stack([pose[:, 0] - ref.x, pose[:, 1] - ref.y,
                                state.xi * np.cos(th) - ref.dx, state.xi * np.sin(th) - ref.dy])
        if k == steps:
            break
        out = control_step(state, pose, nb, forcing, gains, tr, robot, h)
        sat[k] = out.v < state.xi * (1 - 1e-12)
        clamp[k] = out.next_state.xi <= tr.xi_min
        scale = np.where(out.v > 0, state.xi / np.maximum(out.v, 1e-300), 1.0)
        peak[k] = state.xi + np.abs(out.omega) * scale * 0.5 * robot.wheel_base
        pose = unicycle_step(pose, out.v, out.omega, h)
        state = out.next_state
    return {"z": z, "saturated": sat, "clamped": clamp, "peak_wheel": peak}


class InjectedLocalization(IdealLocalization):
    """Ideal localization with constant injected errors (module notes).

    Parameters
    ----------
    w_phase
        ``(N,)`` rad: robot ``a`` adds ``w_phase[a]`` to every neighbour phase it hears.
    w_pose
        ``(N,)`` m: robot ``a`` believes itself this far ahead along the tangent.
    """

    mode = "ideal"

    def __init__(self, w_phase: NDArray[np.float64], w_pose: NDArray[np.float64]) -> None:
        self.w_phase = np.asarray(w_phase, dtype=float)
        self.w_pose = np.asarray(w_pose, dtype=float)

    def believe(self, world: World, cols: NDArray[np.int64]) -> Belief:
        true = polar_of_pose(world.pose[cols], world.target[:2])
        phi = true[:, 2]
        pose = world.pose[cols].copy()
        pose[:, 0] -= world.target[0] + self.w_pose[cols] * np.sin(phi)
        pose[:, 1] += -world.target[1] + self.w_pose[cols] * np.cos(phi)
        return Belief(pose, polar_of_pose(pose))

    def phase_rotations(self, cols: NDArray[np.int64]) -> NDArray[np.float64]:
        rot = np.repeat(self.w_phase[cols][:, None], len(cols), axis=1)
        np.fill_diagonal(rot, 0.0)
        return rot


def run_injected(w_phase: tuple[float, ...], w_pose: tuple[float, ...],
                 K_phi: float | None = None, duration: float = HORIZON) -> Any:
    """``paper-fig4`` (ideal, seed 0, recorded at every step) with the injected errors."""
    from encircle_core.sim.simulate import run_strategy

    sc = _scenario().replace(duration=duration, record_every=1)
    if K_phi is not None:
        sc = sc.with_gains(K_phi=K_phi)
    loc = InjectedLocalization(np.array(w_phase), np.array(w_pose))
    return run_strategy(sc, loc, np.random.default_rng(sc.seed))


@lru_cache(maxsize=1)
def laser_run() -> Any:
    """``paper-fig4`` with the laser in the loop, seed 0, ``LASER_DURATION`` s, recorded at
    every step (cached: closed-loop-local, -roa, -iss and their mutants use it; they share
    a claim group, so one worker runs it once, :class:`proofs.registry.Claim`)."""
    from encircle_core.sim.simulate import simulate

    sc = _scenario().replace(record_every=1)
    return simulate(sc, localization="laser", duration=LASER_DURATION, seed=0)


@lru_cache(maxsize=1)
def laser_measurements() -> dict[str, NDArray[Any]]:
    """:func:`loop_measurements` of :func:`laser_run` over ``[0, HORIZON)`` (cached: the
    region-of-attraction and ISS claims read windows of it, :func:`window`)."""
    return loop_measurements(laser_run(), 0.0, HORIZON)


def window(me: dict[str, NDArray[Any]], t0: float, t1: float) -> dict[str, NDArray[Any]]:
    """The steps of measurements ``me`` with ``t0 <= t < t1`` (each step is measured on its
    own, so this equals :func:`loop_measurements` over that window)."""
    keep = (me["t"] >= t0) & (me["t"] < t1)
    return {k: v[keep] for k, v in me.items()}


def phase_gaps(phi: NDArray[np.float64]) -> NDArray[np.float64]:
    """The gaps between consecutive phases about the target (sorted, cyclic; sum 2 pi)."""
    p = np.sort(np.mod(phi, 2 * np.pi))
    return np.diff(np.concatenate([p, [p[0] + 2 * np.pi]]))


def _ring_error(phi: NDArray[np.float64]) -> NDArray[np.float64]:
    """``e_phi,i`` of each robot (in the given order) on the ring of ``phi``."""
    order = np.argsort(np.mod(phi, 2 * np.pi))
    g = phase_gaps(phi)
    e = np.empty(len(phi))
    e[order] = 0.5 * (g - np.roll(g, 1))
    return e


def loop_measurements(run: Any, t0: float, t1: float) -> dict[str, NDArray[Any]]:
    """Per recorded step in ``[t0, t1)`` (steps with at least 2 robots): see the module
    notes. Arrays over steps (and robots, in column order, NaN where absent)."""
    a = run.arrays
    sc = run.scenario
    pl = sc.planner
    half = 0.5 * sc.robot.wheel_base
    vmax = sc.robot.max_wheel_speed
    sel = np.flatnonzero((a["t"] >= t0) & (a["t"] < t1))
    T, N = len(sel), a["pose"].shape[1]
    out: dict[str, NDArray[Any]] = {
        "t": a["t"][sel], "eps_true": np.full(T, np.nan), "eps_ref": np.full(T, np.nan),
        "delta_ref": np.full((T, N), np.nan), "z_ctrl": np.full((T, N, 4), np.nan),
        "z_true": np.full((T, N, 4), np.nan), "p_loc": np.full((T, N), np.nan),
        "w_vel": np.full((T, N), np.nan), "theta_loc": np.full((T, N), np.nan),
        "rho_err": np.full((T, N), np.nan), "e_phi": np.full((T, N), np.nan),
        "saturated": np.zeros((T, N), dtype=bool), "n": np.zeros(T, dtype=int)}
    for r, k in enumerate(sel):
        idx = np.flatnonzero(a["active"][k] & np.isfinite(a["ref"][k, :, 0])
                             & np.isfinite(a["est_polar"][k, :, 0]))
        if len(idx) < 2:
            continue
        n = len(idx)
        rho, phi = a["ref"][k, idx, 0], a["ref"][k, idx, 1]
        e = _ring_error(phi)
        dphi = pl.Omega + pl.K_phi * e
        drho = pl.K_rho * (pl.R - rho)
        c, s = np.cos(phi), np.sin(phi)
        yd = np.stack([rho * c, rho * s], -1)
        vd = np.stack([drho * c - rho * dphi * s, drho * s + rho * dphi * c], -1)
        est = a["est_polar"][k, idx]
        th_est = est[:, 2] + np.pi - est[:, 1]
        y_est = np.stack([est[:, 0] * np.cos(est[:, 2]), est[:, 0] * np.sin(est[:, 2])], -1)
        pose = a["pose"][k, idx]
        y = pose[:, :2] - a["target"][k]
        xi, om = a["cmd"][k, idx, 0], a["cmd"][k, idx, 1]
        w_est = xi[:, None] * np.stack([np.cos(th_est), np.sin(th_est)], -1)
        w = xi[:, None] * np.stack([np.cos(pose[:, 2]), np.sin(pose[:, 2])], -1)
        out["z_ctrl"][r, idx] = np.concatenate([y_est - yd, w_est - vd], -1)
        out["z_true"][r, idx] = np.concatenate([y - yd, w - vd], -1)
        out["p_loc"][r, idx] = np.hypot(*(y_est - y).T)
        out["w_vel"][r, idx] = np.hypot(*(w_est - w).T)
        out["theta_loc"][r, idx] = np.abs(wrap_angle(th_est - pose[:, 2]))
        out["rho_err"][r, idx] = np.abs(rho - pl.R)
        out["e_phi"][r, idx] = np.abs(e)
        out["saturated"][r, idx] = xi + np.abs(om) * half >= vmax * (1 - 1e-9)
        true_phi = np.arctan2(y[:, 1], y[:, 0])
        out["eps_true"][r] = np.max(np.abs(phase_gaps(true_phi) - 2 * np.pi / n))
        dref = phase_gaps(phi) - 2 * np.pi / n
        out["delta_ref"][r, :n] = dref
        out["eps_ref"][r] = np.max(np.abs(dref))
        out["n"][r] = n
    return out
