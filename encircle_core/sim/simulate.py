"""The simulation loop, at the control period ``dt``: world -> (true polar state) ->
controller -> world with ideal localization, or world -> on-board laser, detector and
mutual localizer (:mod:`encircle_core.sim.agent`) -> controller -> world with laser
localization. See DESIGN.md section 5 for the run file."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import (
    ControllerState,
    ControlOutput,
    control_step,
    output_of_polar,
)
from encircle_core.control.dfl import init_xi
from encircle_core.control.exosystems import planner_rates
from encircle_core.control.flatness import flat_map
from encircle_core.control.geometry import polar_of_pose, pose_of_polar, wrap_angle
from encircle_core.control.unicycle import unicycle_step
from encircle_core.errors import ConfigError, SimulationError
from encircle_core.localization.se2 import relative_pose
from encircle_core.sim.agent import TARGET, AgentParams, Agents, localization_metrics
from encircle_core.sim.metrics import run_metrics
from encircle_core.sim.radio_ideal import hearing_matrix, radio_neighbours
from encircle_core.sim.run import Run
from encircle_core.sim.scenario import Scenario

__all__ = ["LOCALIZATION_MODES", "simulate"]

LOCALIZATION_MODES = ("ideal", "laser")
ENGINES = ("compiled", "numpy")


def simulate(
    scenario: Scenario,
    *,
    localization: str = "ideal",
    seed: int | None = None,
    duration: float | None = None,
    engine: str = "compiled",
) -> Run:
    """Run ``scenario`` and return the recorded :class:`Run`.

    Parameters
    ----------
    localization
        ``"ideal"``: each robot knows its true (rho, gamma, phi) about the target.
        ``"laser"``: each robot estimates it with its laser, detector and mutual
        localizer (:mod:`encircle_core.sim.agent`); it stands still until it has an
        estimate (``est_polar`` NaN until then).
    seed
        Overrides the scenario's seed (the source of every random number of the run).
    duration
        Overrides the scenario's duration (s).
    engine
        Ideal localization only: ``"compiled"`` runs the numba kernel
        (:func:`encircle_core.kernel.run_ideal_compiled`), ``"numpy"`` the reference loop
        below; they agree to rounding (the tests hold them to 1e-9).

    Returns
    -------
    Run
        The recorded run; ``run.scenario`` is the scenario as run (its ``duration`` and
        ``seed`` are the ones used).

    Raises
    ------
    ConfigError
        For an unknown engine or localization mode, a non-positive duration or a negative
        seed.
    SimulationError
        When a robot reaches the target's position.
    """
    if engine not in ENGINES:
        raise ConfigError(f"unknown engine {engine!r} (choose from {', '.join(ENGINES)})")
    if localization not in LOCALIZATION_MODES:
        raise ConfigError(f"unknown localization {localization!r} "
                          f"(choose from {', '.join(LOCALIZATION_MODES)})")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration must be a positive number of seconds, not {duration!r}")
    seed = scenario.seed if seed is None else seed
    if seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, not {seed}")
    rng = np.random.default_rng(seed)  # ideal mode draws nothing
    T = scenario.duration if duration is None else float(duration)
    scenario = scenario.replace(duration=T, seed=seed)
    if localization == "laser":
        return _simulate_laser(scenario, seed, rng, T)
    if engine == "compiled":
        from encircle_core.kernel import run_ideal_compiled

        arrays, events = run_ideal_compiled(scenario, T)
        ids = [r.id for r in scenario.robots]
        forcing = np.array([scenario.planner.xi.get(rid, 0.0) for rid in ids])
        run = Run(scenario, seed, localization, ids, forcing, arrays, events)
        run.metrics = run_metrics(run)
        return run
    dt, steps, gains, tracker, robot, ids, col, N, forcing = _setup(scenario, T)

    pose = np.full((N, 3), np.nan)
    active = np.zeros(N, dtype=bool)
    ctrl = ControllerState(*(np.zeros(N) for _ in range(4)))
    pending = sorted(scenario.events, key=lambda e: e.time)
    starters = [col[r.id] for r in scenario.robots if r.active]

    rec_idx, out = _run_arrays(steps, scenario.record_every, dt, N)
    Tn = len(rec_idx)
    happened: list[dict[str, Any]] = []
    r_slot = 0

    def join(cols: list[int], t: float, target: NDArray[np.float64]) -> None:
        for c in cols:
            pose[c] = scenario.robots[c].pose
        active[cols] = True
        _start_exosystems(ctrl, np.asarray(cols), polar_of_pose(pose[cols], target),
                          np.flatnonzero(active), pose, scenario, forcing)

    for k in range(steps + 1):
        t = k * dt
        target = np.array(scenario.target_position(t))
        if k == 0:
            join(starters, t, target)
        while pending and pending[0].time <= t + 1e-9:
            ev = pending.pop(0)
            c = col[ev.robot]
            if ev.kind == "join":
                join([c], t, target)
            else:
                active[c] = False
                pose[c] = np.nan
            happened.append({"time": round(t, 9), "kind": ev.kind, "robot": ev.robot,
                             "scheduled": ev.time})
        idx = np.flatnonzero(active)
        polar = polar_of_pose(pose[idx], target)
        if np.any(polar[:, 0] < 1e-9):
            raise SimulationError(f"t={t:.2f} s: a robot reached the target's position; "
                                  "its polar coordinates are undefined")
        sub = ControllerState(*(a[idx] for a in ctrl))
        nb = radio_neighbours(sub.phi_r, pose[idx, :2], scenario.radio.range,
                              scenario.radio.multihop)
        res = control_step(sub, output_of_polar(polar), nb, forcing[idx], gains, tracker, robot, dt)
        v, omega = res.v, res.omega
        if scenario.reference_only:
            r = res.rates
            ref = flat_map(sub.rho_r, r.drho, r.ddrho, sub.phi_r, r.dphi, r.ddphi)
            pose[idx] = pose_of_polar(np.stack([sub.rho_r, ref.gamma, sub.phi_r], -1), target)
            polar = polar_of_pose(pose[idx], target)
            v, omega = ref.v, ref.omega
        if r_slot < Tn and rec_idx[r_slot] == k:
            out["pose"][r_slot] = pose
            out["active"][r_slot] = active
            out["target"][r_slot] = target
            out["est_polar"][r_slot, idx] = polar
            out["ref"][r_slot, idx, 0] = sub.rho_r
            out["ref"][r_slot, idx, 1] = wrap_angle(sub.phi_r)
            out["cmd"][r_slot, idx, 0] = v
            out["cmd"][r_slot, idx, 1] = omega
            out["Omega_r"][r_slot, idx] = sub.Omega_r
            r_slot += 1
        if k == steps:
            break
        if not scenario.reference_only:
            pose[idx] = unicycle_step(pose[idx], v, omega, dt)
        nxt = res.next_state
        for full, part in zip(ctrl, nxt, strict=True):
            full[idx] = part
    run = Run(scenario, seed, localization, ids, forcing, out, happened)
    run.metrics = run_metrics(run)
    return run


def _setup(scenario: Scenario, T: float) -> tuple[Any, ...]:
    """What both loops derive from the scenario: ``dt, steps, gains, tracker, robot, ids,
    col (id -> column), N, forcing``."""
    ids = [r.id for r in scenario.robots]
    forcing = np.array([scenario.planner.xi.get(rid, 0.0) for rid in ids])
    return (scenario.dt, int(round(T / scenario.dt)), scenario.planner.gains(),
            scenario.tracker.gains(), scenario.robot.params(), ids,
            {rid: k for k, rid in enumerate(ids)}, len(ids), forcing)


def _run_arrays(steps: int, every: int, dt: float,
                N: int) -> tuple[NDArray[np.int64], dict[str, NDArray[Any]]]:
    """Recorded step indices and the empty arrays of ``run.npz`` (DESIGN.md section 5)."""
    rec_idx = np.arange(0, steps + 1, every)
    Tn = len(rec_idx)
    return rec_idx, {
        "t": rec_idx * dt,
        "pose": np.full((Tn, N, 3), np.nan),
        "active": np.zeros((Tn, N), dtype=bool),
        "target": np.zeros((Tn, 2)),
        "est_polar": np.full((Tn, N, 3), np.nan),
        "ref": np.full((Tn, N, 2), np.nan),
        "cmd": np.full((Tn, N, 2), np.nan),
        "Omega_r": np.full((Tn, N), np.nan),
    }


def _start_exosystems(ctrl: ControllerState, cols: NDArray[np.int64],
                      polar: NDArray[np.float64], ring: NDArray[np.int64],
                      pose: NDArray[np.float64], scenario: Scenario,
                      forcing: NDArray[np.float64]) -> None:
    """Start the exosystems of robots ``cols`` at their ``polar`` estimate, in place:
    ``rho^r = rho``, ``phi^r = phi``, ``Omega^r = 0``, and the DFL's xi at the reference
    speed given the neighbours on ``ring`` (the robots on the ring, ``cols`` among them)."""
    rho_r, phi_r, Om, xi = ctrl
    rho_r[cols], phi_r[cols], Om[cols] = polar[:, 0], polar[:, 2], 0.0
    radio = scenario.radio
    nb = radio_neighbours(phi_r[ring], pose[ring, :2], radio.range, radio.multihop)
    gains = scenario.planner.gains()
    rates = planner_rates(rho_r[ring], nb, Om[ring], forcing[ring], gains)
    ref = flat_map(rho_r[ring], rates.drho, rates.ddrho, phi_r[ring], rates.dphi,
                   rates.ddphi)
    pick = np.isin(ring, cols)
    xi[ring[pick]] = init_xi(ref.v[pick], scenario.tracker.gains())


def _simulate_laser(scenario: Scenario, seed: int, rng: np.random.Generator, T: float) -> Run:
    """The loop with the on-board agents of :mod:`encircle_core.sim.agent` in it.

    World -> laser scans (every ``round(laser period / dt)`` steps) and noisy odometry ->
    mutual localizers -> each robot's pose in the target frame -> controller -> world.
    A robot without an estimate commands ``v = omega = 0`` and is not on the ring; its
    exosystem starts at its first estimate (as :func:`simulate` starts it at the truth).
    """
    dt, steps, gains, tracker, robot, ids, col, N, forcing = _setup(scenario, T)
    aparams = AgentParams()
    agents = Agents(aparams, rng)
    scan_every = max(1, int(round(aparams.laser.period / dt)))
    radio = scenario.radio

    pose = np.full((N, 3), np.nan)
    active = np.zeros(N, dtype=bool)
    ready = np.zeros(N, dtype=bool)
    ctrl = ControllerState(*(np.zeros(N) for _ in range(4)))
    pending = sorted(scenario.events, key=lambda e: e.time)
    rec_idx, out = _run_arrays(steps, scenario.record_every, dt, N)
    Tn = len(rec_idx)
    happened: list[dict[str, Any]] = []
    r_slot = 0

    def start(cols: NDArray[np.int64], est: NDArray[np.float64]) -> None:
        """Exosystems of the robots ``cols`` at their first estimate (see ``join``)."""
        _start_exosystems(ctrl, cols, polar_of_pose(est[cols]), np.flatnonzero(ready), pose,
                          scenario, forcing)

    for r in scenario.robots:
        if r.active:
            pose[col[r.id]] = r.pose
            active[col[r.id]] = True
            agents.join(r.id)
    target_pose = np.array([*scenario.target_position(0.0), 0.0])
    for k in range(steps + 1):
        t = k * dt
        while pending and pending[0].time <= t + 1e-9:
            ev = pending.pop(0)
            c = col[ev.robot]
            if ev.kind == "join":
                pose[c] = scenario.robots[c].pose
                active[c] = True
                agents.join(ev.robot)
            else:
                active[c] = ready[c] = False
                pose[c] = np.nan
                agents.leave(ev.robot)
            happened.append({"time": round(t, 9), "kind": ev.kind, "robot": ev.robot,
                             "scheduled": ev.time})
        on = np.flatnonzero(active)
        carriers = [ids[c] for c in on] + [TARGET]
        world = np.vstack([pose[on], target_pose])
        hears = hearing_matrix(world[:, :2], radio.range, radio.multihop)
        if k % scan_every == 0:
            agents.sense(carriers, world, hears)
        est = np.full((N, 3), np.nan)
        for c in on:
            q = agents.pose_in_target_frame(ids[c])
            if q is not None:
                est[c] = q
        has = active & np.isfinite(est[:, 0])
        ready &= has
        new = np.flatnonzero(has & ~ready)
        ready |= has
        if len(new):
            start(new, est)
        idx = np.flatnonzero(ready)
        v, omega = np.zeros(N), np.zeros(N)
        res: ControlOutput | None = None
        if len(idx):
            sub = ControllerState(*(a[idx] for a in ctrl))
            nb = radio_neighbours(sub.phi_r, pose[idx, :2], radio.range, radio.multihop)
            res = control_step(sub, est[idx], nb, forcing[idx], gains, tracker, robot, dt)
            v[idx], omega[idx] = res.v, res.omega
        if r_slot < Tn and rec_idx[r_slot] == k:
            out["pose"][r_slot] = pose
            out["active"][r_slot] = active
            out["target"][r_slot] = target_pose[:2]
            out["est_polar"][r_slot, idx] = polar_of_pose(est[idx])
            out["ref"][r_slot, idx, 0] = ctrl.rho_r[idx]
            out["ref"][r_slot, idx, 1] = wrap_angle(ctrl.phi_r[idx])
            out["cmd"][r_slot, on, 0] = v[on]
            out["cmd"][r_slot, on, 1] = omega[on]
            out["Omega_r"][r_slot, idx] = ctrl.Omega_r[idx]
            r_slot += 1
        if k == steps:
            break
        before = world.copy()
        pose[on] = unicycle_step(pose[on], v[on], omega[on], dt)
        target_pose = np.array([*scenario.target_position(t + dt), 0.0])
        after = np.vstack([pose[on], target_pose])
        agents.odometry(carriers, relative_pose(before, after))
        if res is not None:
            for full, part in zip(ctrl, res.next_state, strict=True):
                full[idx] = part

    run = Run(scenario, seed, "laser", ids, forcing, out, happened)
    run.metrics = run_metrics(run)
    run.metrics["localization"] = localization_metrics(run, run.metrics["window_seconds"])
    return run
