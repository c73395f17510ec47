"""The simulation loop, at the control period ``dt``, for every localization strategy:

world -> events -> strategy senses -> each robot's belief of its pose in the target frame
-> ring from the broadcast reference phases (:mod:`encircle_core.sim.phase_radio`: range,
loss, delay) -> controller -> record -> world moves -> strategy reads odometry.

A robot without a belief commands ``v = omega = 0`` and is not on the ring; its exosystem
starts at its first belief (with ideal localization, at its join). See docs/architecture.md
("Run files") for what is recorded.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import ControllerState, control_step
from encircle_core.control.dfl import init_xi
from encircle_core.control.exosystems import PlannerGains, planner_rates
from encircle_core.control.flatness import flat_map
from encircle_core.control.geometry import pose_of_polar, wrap_angle
from encircle_core.control.unicycle import unicycle_step
from encircle_core.errors import ConfigError, SimulationError
from encircle_core.sim.metrics import run_metrics
from encircle_core.sim.phase_radio import PhaseRadio
from encircle_core.sim.radio_ideal import radio_neighbours
from encircle_core.sim.run import Run
from encircle_core.sim.run_arguments import check_run_arguments
from encircle_core.sim.runfile import empty_arrays
from encircle_core.sim.scenario import Event, Scenario
from encircle_core.sim.strategies import (
    LOCALIZATION_MODES,
    Belief,
    Localization,
    World,
    make_localization,
)

#: How the active robots move over one control step: ``(pose (n, 3), v (n,), omega (n,),
#: dt) -> pose (n, 3)``.
Motion = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float],
                  NDArray[np.float64]]

__all__ = ["ENGINES", "LOCALIZATION_MODES", "Motion", "compiled_supports", "run_strategy",
           "simulate"]

#: ``"auto"``: the compiled kernel where it models the scenario (:func:`compiled_supports`),
#: else this module's loop; ``"compiled"``: the kernel, refused where it does not apply;
#: ``"numpy"``: this module's loop (the reference).
ENGINES = ("auto", "compiled", "numpy")


def simulate(
    scenario: Scenario | str | os.PathLike[str],
    *,
    localization: str = "laser",
    seed: int | None = None,
    duration: float | None = None,
    engine: str = "auto",
) -> Run:
    """Run ``scenario`` and return the recorded :class:`Run`.

    Parameters
    ----------
    scenario
        A :class:`Scenario`, or a built-in name or YAML path (:func:`load_scenario`).
    localization
        ``"laser"`` (the default): each robot estimates it with its laser, detector and mutual
        localizer (:mod:`encircle_core.sim.agent`); it stands still until it has an
        estimate (``est_polar`` NaN until then). ``"ideal"``: each robot knows its true
        (rho, gamma, phi) about the target. See :mod:`encircle_core.sim.strategies`.
        A ``reference_only`` scenario runs ideal in every mode: its robots ride their
        references, which need no sensing (``run.localization`` says ``"ideal"``).
    seed
        Overrides the scenario's seed (the source of every random number of the run).
    duration
        Overrides the scenario's duration (s). A run shorter than the scenario ends before
        its later events, which do not happen (``run.events`` lists those that did).
    engine
        Ideal localization can run as one numba function
        (:func:`encircle_core.kernel.run_ideal_compiled`), which agrees with this module's
        loop to rounding (the tests hold the two to 1e-9 over all of ``paper-fig4``):
        ``"auto"`` (default) uses it where it models the scenario, ``"compiled"`` insists
        on it, ``"numpy"`` runs the loop below. The laser always runs the loop below.

    Returns
    -------
    Run
        The recorded run; ``run.scenario`` is the scenario as run (its ``duration`` and
        ``seed`` are the ones used).

    Raises
    ------
    ConfigError
        For an unknown or invalid scenario, an unknown localization mode or engine, an
        engine that does not apply, a duration that is not a positive number of seconds or
        a seed that is not a non-negative integer (one line per problem,
        :func:`encircle_core.sim.run_arguments.check_run_arguments`).
    SimulationError
        When a robot reaches the target's position (the run cannot go on).
    """
    scenario, seed, T = check_run_arguments(scenario, localization=localization, seed=seed,
                                            duration=duration, engine=engine,
                                            modes=LOCALIZATION_MODES, engines=ENGINES)
    rng = np.random.default_rng(seed)
    scenario = scenario.replace(duration=T, seed=seed)
    if scenario.reference_only:
        localization = "ideal"
    if localization == "ideal" and engine != "numpy":
        why = compiled_supports(scenario)
        if why is None:
            return _run_compiled(scenario)
        if engine == "compiled":
            raise ConfigError(f"the compiled kernel does not model {why}; run it with the "
                              "numpy engine")
    elif engine == "compiled":
        raise ConfigError("the compiled kernel runs ideal localization only")
    ids = [r.id for r in scenario.robots]
    return _run_loop(scenario, make_localization(localization, scenario, ids, rng), rng)


def compiled_supports(scenario: Scenario) -> str | None:
    """None when the compiled ideal loop models ``scenario``; else what it lacks (the
    kernel has the ideal radio disc only, no message loss or delay, and the team's planner
    gains for every robot)."""
    if not scenario.radio.ideal:
        return "radio loss or delay"
    if any(r.planner is not None for r in scenario.robots):
        return "per-robot planner gains"
    if any(e.pose is not None for e in scenario.events):
        return "joins at a new pose"
    return None


def _run_compiled(scenario: Scenario) -> Run:
    from encircle_core.kernel import run_ideal_compiled

    arrays, events = run_ideal_compiled(scenario, scenario.duration)
    ids = [r.id for r in scenario.robots]
    forcing = np.array([scenario.planner.xi.get(rid, 0.0) for rid in ids])
    run = Run(scenario, scenario.seed, "ideal", ids, forcing, arrays, events)
    run.metrics = run_metrics(run)
    run.judge()
    return run


@dataclass
class _Loop:
    """The loop's state: the world, who takes part, who acts, the controllers, the events."""

    scenario: Scenario
    ids: list[int]
    forcing: NDArray[np.float64]
    pose: NDArray[np.float64]
    active: NDArray[np.bool_]
    ready: NDArray[np.bool_]
    ctrl: ControllerState
    pending: list[Event]
    happened: list[dict[str, Any]] = field(default_factory=list)

    @classmethod
    def start(cls, scenario: Scenario) -> _Loop:
        ids = [r.id for r in scenario.robots]
        N = len(ids)
        return cls(scenario, ids,
                   np.array([scenario.planner.xi.get(rid, 0.0) for rid in ids]),
                   np.full((N, 3), np.nan), np.zeros(N, dtype=bool), np.zeros(N, dtype=bool),
                   ControllerState(*(np.zeros(N) for _ in range(4))),
                   sorted(scenario.events, key=lambda e: e.time))

    def world(self, t: float) -> World:
        return World(self.pose, self.active,
                     np.array([*self.scenario.target_position(t), 0.0]))


@dataclass
class _Recorder:
    """The arrays of ``run.npz`` and which steps fill them (docs/architecture.md)."""

    steps: np.ndarray
    out: dict[str, NDArray[Any]]
    slot: int = 0

    @classmethod
    def empty(cls, steps: int, every: int, dt: float, N: int) -> _Recorder:
        return cls(np.arange(0, steps + 1, every), empty_arrays(steps, every, dt, N))

    def record(self, k: int, world: World, idx: NDArray[np.int64], polar: NDArray[np.float64],
               sub: ControllerState, v: NDArray[np.float64], omega: NDArray[np.float64],
               frame: NDArray[np.float64] | None = None,
               hypotheses: NDArray[np.float64] | None = None) -> None:
        """Record step ``k`` if it is a recorded one: ``idx`` the acting robots, ``polar``
        their beliefs, ``sub`` their controller state, ``v, omega`` (N,) the commands,
        ``frame`` the orientations of their target frames (added to the phases),
        ``hypotheses`` (one per active robot) how many hypotheses its filters hold."""
        if self.slot >= len(self.steps) or self.steps[self.slot] != k:
            return
        s, o, on = self.slot, self.out, np.flatnonzero(world.active)
        o["pose"][s] = world.pose
        o["active"][s] = world.active
        o["target"][s] = world.target[:2]
        phi_r = sub.phi_r
        if frame is not None:
            polar = polar.copy()
            polar[:, 2] = wrap_angle(polar[:, 2] + frame)
            phi_r = phi_r + frame
        o["est_polar"][s, idx] = polar
        o["ref"][s, idx, 0] = sub.rho_r
        o["ref"][s, idx, 1] = wrap_angle(phi_r)
        o["cmd"][s, on, 0] = v[on]
        o["cmd"][s, on, 1] = omega[on]
        o["Omega_r"][s, idx] = sub.Omega_r
        if hypotheses is not None:
            o["hypotheses"][s, on] = hypotheses
        self.slot += 1


def _apply_events(st: _Loop, t: float, loc: Localization, radio: PhaseRadio) -> None:
    """Joins and kidnaps due at ``t`` (a joining robot appears at its scenario pose)."""
    while st.pending and st.pending[0].time <= t + 1e-9:
        ev = st.pending.pop(0)
        c = st.ids.index(ev.robot)
        if ev.kind == "join":
            st.pose[c] = st.scenario.robots[c].pose if ev.pose is None else ev.pose
            st.active[c] = True
            loc.join(c)
            radio.forget(c)
        else:
            st.active[c] = st.ready[c] = False
            st.pose[c] = np.nan
            loc.leave(c)
            radio.forget(c)
        st.happened.append({"time": round(t, 9), "kind": ev.kind, "robot": ev.robot,
                            "scheduled": ev.time})


def _start_exosystems(st: _Loop, cols: NDArray[np.int64], polar: NDArray[np.float64]) -> None:
    """Start the exosystems of robots ``cols`` at their belief ``polar``, in place:
    ``rho^r = rho``, ``phi^r = phi``, ``Omega^r = 0``, and the DFL's xi at the reference
    speed given their neighbours among the acting robots (``cols`` among them)."""
    rho_r, phi_r, Om, xi = st.ctrl
    rho_r[cols], phi_r[cols], Om[cols] = polar[:, 0], polar[:, 2], 0.0
    ring = np.flatnonzero(st.ready)
    radio = st.scenario.radio
    nb = radio_neighbours(phi_r[ring], st.pose[ring, :2], radio.range, radio.multihop)
    gains = _of_robots(st.scenario.robot_gains(st.ids), ring)
    rates = planner_rates(rho_r[ring], nb, Om[ring], st.forcing[ring], gains)
    ref = flat_map(rho_r[ring], rates.drho, rates.ddrho, phi_r[ring], rates.dphi, rates.ddphi)
    pick = np.isin(ring, cols)
    xi[ring[pick]] = init_xi(ref.v[pick], st.scenario.tracker.gains)


def _of_robots(gains: PlannerGains, cols: NDArray[np.int64]) -> PlannerGains:
    """The gains of the robots ``cols``: per-robot gains (``robots[].planner``) are arrays
    over all columns, picked here; the team's scalars pass through."""
    per = {k: getattr(gains, k)[cols] for k in ("K_rho", "K_phi", "Omega")
           if isinstance(getattr(gains, k), np.ndarray)}
    return gains.per_robot(**per) if per else gains


def _update_ready(st: _Loop, belief: Belief, on: NDArray[np.int64]) -> None:
    """Robots with a belief act; those with a first belief start their exosystems."""
    has = np.zeros_like(st.active)
    has[on] = np.isfinite(belief.pose[:, 0])
    if np.array_equal(has, st.ready):
        return
    st.ready &= has
    new = np.flatnonzero(has & ~st.ready)
    st.ready |= has
    if len(new):
        _start_exosystems(st, new, belief.polar[np.searchsorted(on, new)])


def run_strategy(scenario: Scenario, localization: Localization,
                 rng: np.random.Generator, motion: Motion = unicycle_step) -> Run:
    """Run the loop with a strategy the caller made (:func:`make_localization`) and keeps,
    to inspect its on-board state afterwards; ``rng`` must be the generator the strategy
    was made with (the run's single source of randomness). :func:`simulate` is this with
    ``np.random.default_rng(seed)``. A ``reference_only`` scenario needs no sensing, so a
    strategy other than ``ideal`` is refused for it (ConfigError). ``motion`` moves the
    active robots over a step, ``(pose (n, 3), v, omega, dt) -> pose``: the unicycle by
    default, or a peer simulator's robots driven by the commands."""
    if scenario.reference_only and localization.mode != "ideal":
        raise ConfigError(f"reference_only: the robots ride their references, which need no "
                          f"sensing; {localization.mode} localization has nothing to do "
                          "(use the ideal strategy)")
    return _run_loop(scenario, localization, rng, motion)


def _run_loop(scenario: Scenario, loc: Localization, rng: np.random.Generator,
              motion: Motion = unicycle_step) -> Run:
    dt = scenario.dt
    steps = int(round(scenario.duration / dt))
    team_gains = scenario.robot_gains([r.id for r in scenario.robots])
    tracker = scenario.tracker.gains
    robot = scenario.robot.params
    st = _Loop.start(scenario)
    N = len(st.ids)
    rec = _Recorder.empty(steps, scenario.record_every, dt, N)
    radio = PhaseRadio(scenario.radio, N, dt, rng)
    for r in scenario.robots:
        if r.active:
            c = st.ids.index(r.id)
            st.pose[c], st.active[c] = r.pose, True
            loc.join(c)
    for k in range(steps + 1):
        t = k * dt
        _apply_events(st, t, loc, radio)
        world = st.world(t)
        on = np.flatnonzero(st.active)
        d = st.pose[on, :2] - world.target[:2]
        if np.any(d[:, 0] ** 2 + d[:, 1] ** 2 < 1e-18):
            raise SimulationError(f"t={t:.2f} s: a robot reached the target's position; "
                                  "its polar coordinates are undefined")
        loc.sense(k, world)
        belief = loc.believe(world, on)
        _update_ready(st, belief, on)
        idx = np.flatnonzero(st.ready)
        frame = belief.frame
        if len(idx) == len(on):
            rel, polar = belief.pose, belief.polar
        else:
            pick = np.searchsorted(on, idx)
            rel, polar = belief.pose[pick], belief.polar[pick]
            frame = None if frame is None else frame[pick]
        sub = ControllerState(*(a[idx] for a in st.ctrl))
        v, omega = np.zeros(N), np.zeros(N)
        res = None
        if len(idx):
            nb, heard_dphi = radio.neighbours(k, st.pose, idx, sub.phi_r,
                                              loc.phase_rotations(idx))
            res = control_step(sub, rel, nb, st.forcing[idx], _of_robots(team_gains, idx),
                               tracker, robot, dt,
                               heard_dphi)
            v[idx], omega[idx] = res.v, res.omega
            radio.sent_rates(k, idx, res.rates.dphi)
        before = World(st.pose.copy(), st.active.copy(), world.target) if loc.odometric \
            else world
        if scenario.reference_only and res is not None:
            r = res.rates
            ref = flat_map(sub.rho_r, r.drho, r.ddrho, sub.phi_r, r.dphi, r.ddphi)
            st.pose[idx] = pose_of_polar(np.stack([sub.rho_r, ref.gamma, sub.phi_r], -1),
                                         world.target[:2])
            polar = loc.believe(world, idx).polar
            v[idx], omega[idx] = ref.v, ref.omega
        rec.record(k, world, idx, polar, sub, v, omega, frame, belief.hypotheses)
        if k == steps:
            break
        if not scenario.reference_only:
            st.pose[on] = motion(st.pose[on], v[on], omega[on], dt)
        if loc.odometric:
            loc.odometry(before, st.world((k + 1) * dt))
        if res is not None:
            for full, part in zip(st.ctrl, res.next_state, strict=True):
                full[idx] = part
    run = Run(scenario, scenario.seed, loc.mode, st.ids, st.forcing, rec.out, st.happened)
    run.metrics = run_metrics(run)
    run.metrics.update(loc.metrics(run))
    run.judge()
    return run
