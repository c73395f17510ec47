"""The simulation loop, at the control period ``dt``, for every scenario and localization
strategy:

world -> events -> strategy senses -> each robot's belief of its pose in the target frame
-> ring from the broadcast reference phases (:mod:`encircle_core.sim.phase_radio`: range,
loss, delay) -> the control period -> record -> world moves -> strategy reads odometry.

The control period is one definition with a numpy and a compiled implementation
(:mod:`encircle_core.sim.control_period`, the run's ``backend``). With ideal localization,
the ideal radio and the unicycle, the compiled backend hands each stretch between two
events to :func:`encircle_core.kernel.period.advance` (the same period, the ring and the
unicycle step, no events, target path or recording of its own); everything else runs
step by step here. A robot without a belief is not on the ring and stands still, then
turns in place to search (``localization.search``, :mod:`encircle_core.sim.search`); its
exosystem starts at its first belief (with ideal localization, at its join). See
docs/architecture.md ("The loop and the period", "Run files").
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import ControllerState
from encircle_core.control.dfl import init_xi
from encircle_core.control.exosystems import planner_rates
from encircle_core.control.flatness import flat_map
from encircle_core.control.geometry import pose_of_polar
from encircle_core.control.unicycle import unicycle_step
from encircle_core.errors import ConfigError, SimulationError
from encircle_core.sim import search
from encircle_core.sim.control_period import BACKENDS, ControlPeriod, gains_of_robots
from encircle_core.sim.metrics import run_metrics
from encircle_core.sim.phase_radio import PhaseRadio
from encircle_core.sim.radio_ideal import radio_neighbours
from encircle_core.sim.recorder import Recorder, target_path
from encircle_core.sim.run import Run
from encircle_core.sim.run_arguments import check_run_arguments
from encircle_core.sim.scenario import (
    EVENT_SLACK,
    Event,
    Scenario,
    event_record,
    pop_due_events,
)
from encircle_core.sim.strategies import (
    LOCALIZATION_MODES,
    Belief,
    IdealLocalization,
    Localization,
    World,
    make_localization,
)

#: How the active robots move over one control step: ``(pose (n, 3), v (n,), omega (n,),
#: dt) -> pose (n, 3)``.
Motion = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float],
                  NDArray[np.float64]]

__all__ = ["BACKENDS", "LOCALIZATION_MODES", "Motion", "run_strategy", "simulate"]

#: The old ``engine`` words and the backend each now means (``engine`` is deprecated).
ENGINE_WORDS = {"numpy": "reference", "compiled": "compiled", "auto": "compiled"}


def simulate(
    scenario: Scenario | str | os.PathLike[str],
    *,
    localization: str | None = None,
    seed: int | None = None,
    duration: float | None = None,
    backend: str = "compiled",
    engine: str | None = None,
) -> Run:
    """Run ``scenario`` and return the recorded :class:`Run`.

    Parameters
    ----------
    scenario
        A :class:`Scenario`, or a built-in name or YAML path (:func:`load_scenario`).
    localization
        Overrides the scenario's ``localization.mode`` (whose default is ``"laser"``).
        ``"laser"``: each robot estimates it with its laser, detector and mutual
        localizer (:mod:`encircle_core.sim.agent`); until it has an estimate
        (``est_polar`` NaN until then) it stands still, then turns in place to search
        (:mod:`encircle_core.sim.search`). ``"ideal"``: each robot knows its true
        (rho, gamma, phi) about the target. See :mod:`encircle_core.sim.strategies`.
        A ``reference_only`` scenario runs ideal in every mode: its robots ride their
        references, which need no sensing (``run.localization`` says ``"ideal"``).
    seed
        Overrides the scenario's seed (the source of every random number of the run).
    duration
        Overrides the scenario's duration (s). A run shorter than the scenario ends before
        its later events, which do not happen (``run.events`` lists those that did).
    backend
        The control period's implementation: ``"compiled"`` (numba, the default) or
        ``"reference"`` (numpy); the tests hold the two to 1e-9 over all of
        ``paper-fig4`` (:mod:`encircle_core.sim.control_period`). Every scenario and
        localization mode runs with either.
    engine
        Deprecated spelling of ``backend`` (``"numpy"`` is ``"reference"``, ``"auto"``
        and ``"compiled"`` are ``"compiled"``); it warns and is mapped.

    Returns
    -------
    Run
        The recorded run; ``run.scenario`` is the scenario as run (its ``duration`` and
        ``seed`` are the ones used).

    Raises
    ------
    ConfigError
        For an unknown or invalid scenario, an unknown localization mode or backend, a
        duration that is not a positive number of seconds or a seed that is not a
        non-negative integer (one line per problem,
        :func:`encircle_core.sim.run_arguments.check_run_arguments`).
    SimulationError
        When a robot reaches the target's position (the run cannot go on).
    """
    backend = backend_of(backend, engine)
    scenario, seed, T = check_run_arguments(scenario, localization=localization, seed=seed,
                                            duration=duration, backend=backend,
                                            modes=LOCALIZATION_MODES, backends=BACKENDS)
    localization = scenario.localization.mode if localization is None else localization
    rng = np.random.default_rng(seed)
    if (T, seed) != (scenario.duration, scenario.seed):  # (validation is O(n^2) in robots)
        scenario = scenario.replace(duration=T, seed=seed)
    if scenario.reference_only:
        localization = "ideal"
    ids = [r.id for r in scenario.robots]
    return _run_loop(scenario, make_localization(localization, scenario, ids, rng), rng,
                     backend=backend)


def backend_of(backend: Any, engine: Any) -> Any:
    """``backend``, or the backend the deprecated ``engine`` word names (with a
    :class:`DeprecationWarning`; an unknown word is passed on for the argument check)."""
    if engine is None:
        return backend
    mapped = ENGINE_WORDS.get(engine, engine) if isinstance(engine, str) else engine
    warnings.warn(f"engine= is deprecated: use backend= ('compiled' or 'reference'); "
                  f"engine={engine!r} is backend={mapped!r}", DeprecationWarning, stacklevel=3)
    return mapped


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
    #: seconds each robot has been active without a belief (:mod:`encircle_core.sim.search`)
    waited: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def start(cls, scenario: Scenario) -> _Loop:
        ids = [r.id for r in scenario.robots]
        N = len(ids)
        return cls(scenario, ids,
                   np.array([scenario.planner.forcing.get(rid, 0.0) for rid in ids]),
                   np.full((N, 3), np.nan), np.zeros(N, dtype=bool), np.zeros(N, dtype=bool),
                   ControllerState(*(np.zeros(N) for _ in range(4))),
                   sorted(scenario.events, key=lambda e: e.time), waited=np.zeros(N))

    def world(self, target: NDArray[np.float64]) -> World:
        """The world now, the target at ``target`` ``(x, y)`` (a row of the run's path)."""
        return World(self.pose, self.active, np.array([target[0], target[1], 0.0]))

    def next_event_step(self, k: int, steps: int) -> int:
        """The first step after ``k`` at which an event is due (``time <= j dt +
        EVENT_SLACK``, the test of :func:`pop_due_events`), or ``steps + 1`` when none is."""
        if not self.pending:
            return steps + 1
        dt, time = self.scenario.dt, self.pending[0].time
        j = max(k + 1, int(np.floor((time - EVENT_SLACK) / dt)) - 1)
        while not time <= j * dt + EVENT_SLACK:
            j += 1
        return min(j, steps + 1)


def _apply_events(st: _Loop, t: float, loc: Localization, radio: PhaseRadio) -> None:
    """Joins and kidnaps due at ``t`` (a joining robot appears at its scenario pose)."""
    for ev in pop_due_events(st.pending, t):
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
        st.happened.append(event_record(ev, t))


def _start_exosystems(st: _Loop, cols: NDArray[np.int64], polar: NDArray[np.float64]) -> None:
    """Start the exosystems of robots ``cols`` at their belief ``polar``, in place:
    ``rho^r = rho``, ``phi^r = phi``, ``Omega^r = 0``, and the DFL's xi at the reference
    speed given their neighbours among the acting robots (``cols`` among them)."""
    rho_r, phi_r, Om, xi = st.ctrl
    rho_r[cols], phi_r[cols], Om[cols] = polar[:, 0], polar[:, 2], 0.0
    ring = st.ready.nonzero()[0]
    radio = st.scenario.radio
    nb = radio_neighbours(phi_r[ring], st.pose[ring, :2], radio.range, radio.multihop)
    gains = gains_of_robots(st.scenario.robot_gains(st.ids), ring)
    rates = planner_rates(rho_r[ring], nb, Om[ring], st.forcing[ring], gains)
    ref = flat_map(rho_r[ring], rates.drho, rates.ddrho, phi_r[ring], rates.dphi, rates.ddphi)
    pick = np.isin(ring, cols)
    xi[ring[pick]] = init_xi(ref.v[pick], st.scenario.tracker.gains)


def _update_ready(st: _Loop, belief: Belief, on: NDArray[np.int64]) -> None:
    """Robots with a belief act; those with a first belief start their exosystems."""
    has = np.zeros(len(st.active), dtype=bool)
    has[on] = np.isfinite(belief.pose[:, 0])
    if has.tobytes() == st.ready.tobytes():  # (array_equal costs more on a few rows)
        return
    st.ready &= has
    new = np.flatnonzero(has & ~st.ready)
    st.ready |= has
    if len(new):
        _start_exosystems(st, new, belief.polar[np.searchsorted(on, new)])


def run_strategy(scenario: Scenario, localization: Localization,
                 rng: np.random.Generator, motion: Motion = unicycle_step,
                 backend: str = "compiled") -> Run:
    """Run the loop with a strategy the caller made (:func:`make_localization`) and keeps,
    to inspect its on-board state afterwards; ``rng`` must be the generator the strategy
    was made with (the run's single source of randomness). :func:`simulate` is this with
    ``np.random.default_rng(seed)``. A ``reference_only`` scenario needs no sensing, so a
    strategy other than ``ideal`` is refused for it (ConfigError). ``motion`` moves the
    active robots over a step, ``(pose (n, 3), v, omega, dt) -> pose``: the unicycle by
    default, or a peer simulator's robots driven by the commands. ``backend``: the control
    period's implementation, as for :func:`simulate`."""
    if scenario.reference_only and localization.mode != "ideal":
        raise ConfigError(f"reference_only: the robots ride their references, which need no "
                          f"sensing; {localization.mode} localization has nothing to do "
                          "(use the ideal strategy)")
    if backend not in BACKENDS:
        raise ConfigError(f"unknown backend {backend!r} (choose from {', '.join(BACKENDS)})")
    return _run_loop(scenario, localization, rng, motion, backend)


def _run_loop(scenario: Scenario, loc: Localization, rng: np.random.Generator,
              motion: Motion = unicycle_step, backend: str = "compiled") -> Run:
    dt = scenario.dt
    steps = int(round(scenario.duration / dt))
    period = ControlPeriod(scenario, [r.id for r in scenario.robots], backend)
    st = _Loop.start(scenario)
    N = len(st.ids)
    rec = Recorder.empty(steps, scenario.record_every, dt, N)
    radio = PhaseRadio(scenario.radio, N, dt, rng)
    path = target_path(scenario.target.position, scenario.target.waypoints,
                       np.arange(steps + 1) * dt)
    blocks = (period.params is not None and type(loc) is IdealLocalization and radio.ideal
              and motion is unicycle_step and not scenario.reference_only)
    if motion is unicycle_step and period.params is not None:
        from encircle_core.kernel.control import unicycle_step_compiled

        motion = unicycle_step_compiled
    for c, r in enumerate(scenario.robots):
        if r.active:
            st.pose[c], st.active[c] = r.pose, True
            loc.join(c)
    k = 0
    while k <= steps:
        _apply_events(st, k * dt, loc, radio)
        if blocks:
            k = _advance_block(st, k, steps, loc, path, period, rec)
        else:
            _one_step(st, k, steps, loc, path, period, radio, rec, motion)
            k += 1
    run = Run(scenario, scenario.seed, loc.mode, st.ids, st.forcing, rec.out, st.happened)
    run.metrics = run_metrics(run)
    run.metrics.update(loc.metrics(run))
    run.judge()
    return run


def _check_off_target(world: World, on: NDArray[np.int64], t: float) -> None:
    """Stop when an active robot stands on the target (squared distance below 1e-18),
    on Python floats: a team's few rows cost less than the array temporaries."""
    tx, ty = float(world.target[0]), float(world.target[1])
    for x, y in world.pose[on, :2].tolist():
        dx, dy = x - tx, y - ty
        if dx * dx + dy * dy < 1e-18:
            _stopped(t)


def _stopped(t: float) -> None:
    raise SimulationError(f"t={t:.2f} s: a robot reached the target's position; "
                          "its polar coordinates are undefined")


def _advance_block(st: _Loop, k: int, steps: int, loc: Localization,
                   path: NDArray[np.float64], period: ControlPeriod, rec: Recorder) -> int:
    """Steps ``k`` up to the next event (or the end) in one compiled call; returns the
    step after them. Ideal localization: every active robot acts from its join on."""
    from encircle_core.kernel.period import advance

    world = st.world(path[k])
    on = st.active.nonzero()[0]
    _check_off_target(world, on, k * st.scenario.dt)
    _update_ready(st, loc.believe(world, on), on)
    end = st.next_event_step(k, steps)
    K, m = end - k, len(on)
    out = (np.empty((K, m, 3)), np.empty((K, m, 3)), np.empty((K, m, 2)),
           np.empty((K, m, 2)), np.empty((K, m)))
    radio = st.scenario.radio
    fail = advance(st.pose, on, *st.ctrl, st.forcing, period.params, float(radio.range),
                   bool(radio.multihop), path[k:end], end <= steps, *out)
    if fail >= 0:
        _stopped((k + fail) * st.scenario.dt)
    rec.record_block(k, on, path[k:end], *out)
    return end


def _one_step(st: _Loop, k: int, steps: int, loc: Localization, path: NDArray[np.float64],
              period: ControlPeriod, radio: PhaseRadio, rec: Recorder, motion: Motion) -> None:
    """Step ``k`` (after its events): sense, believe, ring, period, record, move."""
    scenario, dt, N = st.scenario, st.scenario.dt, len(st.ids)
    world = st.world(path[k])
    on = st.active.nonzero()[0]
    _check_off_target(world, on, k * dt)
    loc.sense(k, world)
    belief = loc.believe(world, on)
    _update_ready(st, belief, on)
    idx = st.ready.nonzero()[0]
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
        rotations = loc.phase_rotations(idx)
        if radio.ideal and rotations is None and period.params is not None:
            res = period.with_ideal_ring(idx, sub, rel, st.pose[idx, :2], st.forcing[idx],
                                         scenario.radio.range, scenario.radio.multihop)
        else:
            nb, heard_dphi = radio.neighbours(k, st.pose, idx, sub.phi_r, rotations)
            res = period(idx, sub, rel, nb, st.forcing[idx], heard_dphi)
        v[idx], omega[idx] = res.v, res.omega
        radio.sent_rates(k, idx, res.rates.dphi)
    if loc.search is not None:  # the robots without a belief: still, then turning
        waiting = st.active & ~st.ready
        st.waited = search.waited(st.waited, waiting, dt)
        if len(idx) < len(on):
            omega[waiting] = search.turn_rate(st.waited[waiting], loc.search)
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
        return
    if not scenario.reference_only:
        st.pose[on] = motion(st.pose[on], v[on], omega[on], dt)
    if loc.odometric:
        loc.odometry(before, st.world(path[k + 1]))
    if res is not None:
        for full, part in zip(st.ctrl, res.next_state, strict=True):
            full[idx] = part
