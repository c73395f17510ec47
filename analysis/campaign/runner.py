"""One campaign run, and the campaign as the list of its runs.

A run is the task ``(base scenario, fault, level, sweep value, seed, localization,
tol, hold)``. Its generator ``numpy.random.default_rng(seed)`` draws, in this order, the
start-pose jitter, then the fault's own draws; the simulation gets the same seed. So a
run's row depends on its task alone, never on which worker or executor ran it, and
``results.csv`` is the same whatever the executor.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from analysis.campaign.criteria import judge
from analysis.campaign.executors import map_tasks
from analysis.campaign.faults import (
    Injection,
    check_supported,
    get_fault,
    jitter_start,
    strip_events,
)
from analysis.campaign.sweep import check_sweep, set_key
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import Scenario, scenario_from_dict
from encircle_core.sim.simulate import LOCALIZATION_MODES, simulate

DEFAULT_DURATION = 200.0
"""Seconds per campaign run unless told otherwise (the laser loop runs ~0.15 s per
simulated second on this machine; faults strike 60-90 s in)."""
DEFAULT_HOLD = 10.0
"""Seconds at the end of a run over which the formation must stay in the band."""


@dataclass(frozen=True)
class Task:
    """One run of a campaign (see the module notes)."""

    base: dict[str, Any]
    fault: str
    level: float
    seed: int
    localization: str = "laser"
    tol: float = 0.02
    hold: float = DEFAULT_HOLD
    sweep_key: str | None = None
    sweep_value: float | None = None


def injected(task: Task) -> tuple[Injection, Scenario]:
    """The fault of ``task`` applied to its base (the run's draws, in the run's order),
    and the scenario it gives."""
    rng = np.random.default_rng(task.seed)
    data = copy.deepcopy(task.base)
    if task.sweep_key is not None:
        data = set_key(data, task.sweep_key, task.sweep_value)
    inj = get_fault(task.fault).apply(jitter_start(data, rng), rng, task.level)
    return inj, scenario_from_dict(inj.data, origin=f"{task.fault} seed {task.seed}")


def one_run(task: Task) -> tuple[dict[str, Any], float]:
    """Simulate ``task``; returns its row of ``results.csv`` and its wall-clock seconds."""
    t0 = time.perf_counter()
    inj, sc = injected(task)
    run = simulate(sc, localization=task.localization, seed=task.seed)
    out = judge(run.arrays, sc.planner.R, inj.time, task.tol, task.hold)
    row = {"seed": task.seed, "fault": task.fault, "level": task.level,
           "sweep_value": task.sweep_value, "fault_time": inj.time, "robot": inj.robot,
           "n_after": out.n_after, "success": out.success,
           "recovery_time": out.recovery_time, "radius_err": out.radius_err,
           "spacing_err": out.spacing_err, "phase_err": out.phase_err}
    return row, time.perf_counter() - t0


def campaign_base(scenario: Scenario, duration: float | None = None, *,
                  keep_events: bool = False) -> dict[str, Any]:
    """The base mapping of a campaign: ``scenario`` without its events (and the robots
    that only joined by them), ``duration`` s long (default :data:`DEFAULT_DURATION`);
    with ``keep_events``, the scenario as it is (the fault's events are then added to its
    own) and its own duration unless ``duration`` is given."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    if not keep_events:
        data = strip_events(data)
        data["duration"] = DEFAULT_DURATION if duration is None else float(duration)
    elif duration is not None:
        data["duration"] = float(duration)
    return data


def plan(base: dict[str, Any], fault: str, seeds: Iterable[int], *,
         levels: list[float] | None = None, sweep: tuple[str, list[float]] | None = None,
         localization: str = "laser", tol: float | None = None,
         hold: float = DEFAULT_HOLD) -> list[Task]:
    """The tasks of a campaign, validated: one per (level, sweep value, seed), in that
    order. Raises ConfigError before anything runs."""
    f = get_fault(fault)
    if localization not in LOCALIZATION_MODES:
        raise ConfigError(f"unknown localization {localization!r} "
                          f"(choose from {', '.join(LOCALIZATION_MODES)})")
    if f.laser_only and localization != "laser":
        raise ConfigError(f"fault {fault} acts on the laser localization; it does not apply "
                          f"with {localization} localization")
    tol = f.tol if tol is None else tol
    if not 0 < tol < 1:
        raise ConfigError(f"tolerance must be in (0, 1), not {tol}")
    if not 0 < hold < base["duration"]:
        raise ConfigError(f"hold must be in (0, duration = {base['duration']} s), not {hold}")
    seeds = list(seeds)
    if not seeds or min(seeds) < 0:
        raise ConfigError("seeds must be a non-empty list of non-negative integers")
    check_supported(f, base)
    levels = [f.default] if levels is None else levels
    key, values = sweep if sweep is not None else (None, [None])
    if key is not None:
        check_sweep(base, key, values)
    tasks = [Task(base, fault, float(lv), int(s), localization, tol, hold, key, v)
             for lv in levels for v in values for s in seeds]
    for lv in levels:  # each level applies (bad magnitudes fail here, not in a worker)
        for v in values:
            probe = base if key is None else set_key(copy.deepcopy(base), key, v)
            inj = f.apply(jitter_start(copy.deepcopy(probe), np.random.default_rng(0)),
                          np.random.default_rng(0), lv)
            scenario_from_dict(inj.data, origin=f"{fault} at level {lv:g}")
    return tasks


def run_campaign(tasks: list[Task], *, executor: str = "processes", workers: int | None = None,
                 scheduler: str | None = None, progress: bool = False,
                 store: Any = None) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run ``tasks``; returns the rows in task order and the timings (wall-clock).

    With ``store`` (a :class:`~analysis.campaign.resume.SeedStore`) the runs it already
    holds are taken from it, not run again, and each new result is saved to it as it
    arrives; the timings list the tasks run now (``computed``, by task index).
    """
    t0 = time.perf_counter()
    done = {} if store is None else store.done()
    todo = [k for k in range(len(tasks)) if k not in done]
    results: dict[int, tuple[dict[str, Any], float]] = dict(done)
    info: dict[str, Any] = {"executor": executor}
    if todo:
        def arrived(j: int, result: tuple[dict[str, Any], float]) -> None:
            results[todo[j]] = result
            if store is not None:
                store.save(todo[j], result)

        _, info = map_tasks(one_run, [tasks[k] for k in todo], executor=executor,
                            workers=workers, scheduler=scheduler, progress=progress,
                            desc=f"campaign {tasks[0].fault}", on_result=arrived)
    rows = [results[k][0] for k in range(len(tasks))]
    timings = {**info, "wall_seconds": time.perf_counter() - t0,
               "run_seconds": [results[k][1] for k in range(len(tasks))],
               "computed": todo, "resumed": len(done)}
    return rows, timings
