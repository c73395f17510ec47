"""``sim``: whole ideal-localization runs of the one loop with the compiled control period
(:mod:`encircle_core.kernel.period`) against the numpy reference period, both through
:func:`encircle_core.sim.simulate.simulate` (``backend="compiled"`` / ``"reference"``,
metrics included) in the same process. Records are wall times in seconds, ``ratio`` =
``baseline / value`` (the speed-up).

* ``sim_fig4_ideal_700s``: the whole ``paper-fig4``;
* ``sim_n1000_ideal_20s``: 1000 robots that all hear each other (a grid 1-4 m round the
  target, radio range 20 m), no events, 20 s;
* ``tune_update_n10_200s``: one slider update of the tuning notebook
  (:func:`analysis.tuning.tune_update` on ``scenario_from_sliders(version=1, n=10)``, 200 s:
  the simulation, the steady-state table, the wheel speeds, the eigenvalue map); baseline
  the same update with the reference backend;
* full mode only, no baseline: ``sim_n10000_range100m_ideal_5s`` and
  ``sim_n10000_range3m_ideal_5s`` (10,000 robots, all hearing each other or over 3 m
  multihop, 5 s; the ``note`` gives the real-time factor, to compare with ARGoS's about
  10,000 simple robots at 1.4x real time).

Not timed here: the one-off compilation on an empty numba cache (about 20 s of CPU; run
with ``NUMBA_CACHE_DIR`` set to an empty directory to see it), which would not fit the
report's time budget per group.

In quick mode the reference baselines run a fraction of the duration and are scaled to the
whole; the record says so in ``note``. Compiled runs are timed after a first call that
compiles the kernels (or loads them from numba's cache).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from analysis.bench import best_time
from encircle_core.sim.scenario import (
    PlannerConfig,
    RadioConfig,
    RobotSpec,
    Scenario,
    load_scenario,
    scenario_from_dict,
)
from encircle_core.sim.simulate import simulate

NAME = "sim"


def seconds_record(name: str, value: float, baseline: float | None,
                   note: str | None = None) -> dict[str, Any]:
    """A benchmark record (the format of ``docs/architecture.md``) for a wall time:
    ``ratio = baseline / value`` (the speed-up)."""
    rec: dict[str, Any] = {"name": name, "value": value, "unit": "s", "baseline": baseline,
                           "ratio": None if not baseline else baseline / value}
    if note:
        rec["note"] = note
    return rec


def grid_team(n: int, R: float, radio_range: float, name: str, validate: bool = True,
              record_every: int = 1, duration: float = 20.0) -> Scenario:
    """``n`` robots on a 0.2 m grid from 1 m outwards round the target, headings 0.7 rad,
    Version 1 (K_rho = K_phi = 0.1, Omega = 0.06), multihop radio, no events, ``duration``
    seconds (a run of the scenario's own duration and seed is not validated again).

    ``validate=False`` skips the scenario's O(n^2) placement check (the grid keeps the
    robots 0.2 m apart and 1 m from the target, more than the body diameter), for teams of
    many thousands.
    """
    side = int(np.ceil(np.sqrt(4 * n))) + 20
    g = (np.arange(side) - side // 2) * 0.2
    xy = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    d = np.hypot(xy[:, 0], xy[:, 1])
    xy = xy[np.argsort(np.where(d >= 1.0, d, np.inf), kind="stable")][:n]
    robots = [{"id": k + 1, "pose": [float(x), float(y), 0.7], "active": True}
              for k, (x, y) in enumerate(xy)]
    data = {"name": name, "duration": duration, "dt": 0.05, "record_every": record_every,
            "planner": {"version": 1, "R": R, "K_rho": 0.1, "K_phi": 0.1, "Omega": 0.06},
            "radio": {"range": radio_range, "multihop": True}, "robots": robots}
    if validate:
        return scenario_from_dict(data, name)
    return Scenario.model_construct(**{
        **data, "planner": PlannerConfig(**data["planner"]), "radio": RadioConfig(**data["radio"]),
        "robots": [RobotSpec(**r) for r in robots]})


def swarm_record(n: int, radio_range: float, T: float) -> dict[str, Any]:
    """Compiled wall time of ``T`` simulated seconds of :func:`grid_team` (n robots,
    recorded once a second) and its real-time factor, for the comparison with ARGoS
    (about 10,000 simple robots at 1.4x real time, Pinciroli et al. 2012); no baseline."""
    sc = grid_team(n, 3.0, radio_range, f"n{n}", validate=False, record_every=20, duration=T)
    simulate(grid_team(3, 3.0, radio_range, "warm-up"), duration=0.1, localization="ideal")
    wall = best_time(lambda: simulate(sc, localization="ideal"), repeat=2, min_time=0.0)
    return seconds_record(f"sim_n{n}_range{radio_range:g}m_ideal_{T:g}s", wall, None,
                          note=f"{T / wall:.1f}x real time (the whole loop, recording at "
                          "1 Hz, metrics included, the scenario not validated)")


def _wall(fn: Any) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _compared(name: str, sc: Scenario, T: float, quick_fraction: float | None,
              repeat: int) -> dict[str, Any]:
    """Compiled vs reference wall time of ``simulate(sc, duration=T)`` (ideal localization),
    or of one tuning-notebook update when ``name`` is ``tune_update_*``."""
    if name.startswith("tune_update"):
        from analysis.tuning import tune_update

        def job(T: float, backend: str) -> Any:
            return tune_update(sc, duration=T, backend=backend)
    else:
        def job(T: float, backend: str) -> Any:
            return simulate(sc, duration=T, localization="ideal", backend=backend)

    job(min(T, 1.0), "compiled")  # compile or load the kernels
    value = best_time(lambda: job(T, "compiled"), repeat=repeat, min_time=0.0)
    if quick_fraction is None:
        base = _wall(lambda: job(T, "reference"))
        return seconds_record(name, value, base)
    part = T * quick_fraction
    base = _wall(lambda: job(part, "reference")) / quick_fraction
    return seconds_record(name, value, base, note=f"baseline: the reference backend over "
                          f"{part:g} s of the {T:g} s, scaled by {1 / quick_fraction:g}")


def run(quick: bool = False) -> list[dict[str, Any]]:
    fig4 = load_scenario("paper-fig4")
    from analysis.tuning import scenario_from_sliders

    tune = scenario_from_sliders(version=1, n=10, duration=200.0)
    big = grid_team(1000, 3.0, 20.0, "n1000")
    out = [
        _compared("sim_fig4_ideal_700s", fig4, fig4.duration, 0.1 if quick else None,
                  2 if quick else 5),
        _compared("sim_n1000_ideal_20s", big, 20.0, 0.1 if quick else None, 1 if quick else 3),
        _compared("tune_update_n10_200s", tune, 200.0, 0.25 if quick else None,
                  3 if quick else 7),
    ]
    if not quick:
        out += [swarm_record(10_000, 100.0, 5.0), swarm_record(10_000, 3.0, 5.0)]
    return out
