"""The simulation loop with ideal localization: world -> (true polar state) -> controller
-> world, at the control period ``dt``. See DESIGN.md section 5 for the run file."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import ControllerState, control_step, output_of_polar
from encircle_core.control.dfl import init_xi
from encircle_core.control.exosystems import planner_rates
from encircle_core.control.flatness import flat_map
from encircle_core.control.geometry import polar_of_pose, pose_of_polar, wrap_angle
from encircle_core.control.ordering import heard_neighbours
from encircle_core.control.unicycle import unicycle_step
from encircle_core.errors import ConfigError
from encircle_core.sim.radio_ideal import hearing_matrix
from encircle_core.sim.scenario import Scenario

LOCALIZATION_MODES = ("ideal", "laser")


@dataclass
class Run:
    """A finished run: the arrays of ``run.npz`` and the facts of ``run.json``."""

    scenario: Scenario
    seed: int
    localization: str
    ids: list[int]
    forcing: NDArray[np.float64]
    arrays: dict[str, NDArray[Any]]
    events: list[dict[str, Any]] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)


def simulate(
    scenario: Scenario,
    *,
    localization: str = "ideal",
    seed: int | None = None,
    duration: float | None = None,
) -> Run:
    """Run ``scenario`` and return the recorded :class:`Run`.

    Parameters
    ----------
    localization
        ``"ideal"``: each robot knows its true (rho, gamma, phi) about the target.
    seed
        Overrides the scenario's seed (the source of every random number of the run).
    duration
        Overrides the scenario's duration (s).
    """
    if localization not in LOCALIZATION_MODES:
        raise ConfigError(f"unknown localization {localization!r} "
                          f"(choose from {', '.join(LOCALIZATION_MODES)})")
    if localization == "laser":
        raise ConfigError("laser localization is not available yet; use --localization "
                          "ideal")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration must be a positive number of seconds, not {duration!r}")
    seed = scenario.seed if seed is None else seed
    if seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, not {seed}")
    rng = np.random.default_rng(seed)  # noqa: F841 - ideal mode draws nothing yet
    T = scenario.duration if duration is None else float(duration)
    dt = scenario.dt
    steps = int(round(T / dt))
    gains = scenario.planner.gains()
    tracker = scenario.tracker.gains()
    robot = scenario.robot.params()
    ids = [r.id for r in scenario.robots]
    col = {rid: k for k, rid in enumerate(ids)}
    N = len(ids)
    forcing = np.array([scenario.planner.xi.get(rid, 0.0) for rid in ids])

    pose = np.full((N, 3), np.nan)
    active = np.zeros(N, dtype=bool)
    ctrl = ControllerState(*(np.zeros(N) for _ in range(4)))
    pending = sorted(scenario.events, key=lambda e: e.time)
    starters = [col[r.id] for r in scenario.robots if r.active]

    rec_idx = np.arange(0, steps + 1, scenario.record_every)
    Tn = len(rec_idx)
    out = {
        "t": rec_idx * dt,
        "pose": np.full((Tn, N, 3), np.nan),
        "active": np.zeros((Tn, N), dtype=bool),
        "target": np.zeros((Tn, 2)),
        "est_polar": np.full((Tn, N, 3), np.nan),
        "ref": np.full((Tn, N, 2), np.nan),
        "cmd": np.full((Tn, N, 2), np.nan),
        "Omega_r": np.full((Tn, N), np.nan),
    }
    happened: list[dict[str, Any]] = []
    r_slot = 0

    def join(cols: list[int], t: float, target: NDArray[np.float64]) -> None:
        nonlocal ctrl
        for c in cols:
            pose[c] = scenario.robots[c].pose
        active[cols] = True
        polar = polar_of_pose(pose[cols], target)
        rho_r, phi_r, Om, xi = (a.copy() for a in ctrl)
        rho_r[cols], phi_r[cols], Om[cols] = polar[:, 0], polar[:, 2], 0.0
        idx = np.flatnonzero(active)
        nb = heard_neighbours(phi_r[idx], hearing_matrix(pose[idx, :2],
                              scenario.radio.range, scenario.radio.multihop))
        rates = planner_rates(rho_r[idx], nb, Om[idx], forcing[idx], gains)
        ref = flat_map(rho_r[idx], rates.drho, rates.ddrho, phi_r[idx], rates.dphi,
                       rates.ddphi)
        pick = np.isin(idx, cols)
        xi[idx[pick]] = init_xi(ref.v[pick], tracker)
        ctrl = ControllerState(rho_r, phi_r, Om, xi)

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
            raise ConfigError(f"t={t:.2f} s: a robot reached the target's position; "
                              "its polar coordinates are undefined")
        sub = ControllerState(*(a[idx] for a in ctrl))
        hears = hearing_matrix(pose[idx, :2], scenario.radio.range, scenario.radio.multihop)
        nb = heard_neighbours(sub.phi_r, hears)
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
    from encircle_core.sim.metrics import run_metrics

    run = Run(scenario, seed, localization, ids, forcing, out, happened)
    run.metrics = run_metrics(run)
    return run
