"""The laser loop end to end: ``paper-fig4`` with on-board laser localization, 700 s.

``value`` is the wall time of the run with the compiled localizer and sensing (the
default), after a 1 s warm-up run that loads the numba caches. ``baseline`` is the same
loop with the plain numpy implementations (the scenario's
``localization.filter.backend: reference``, kept for the tests), timed over a shorter
run and scaled linearly to 700 s; the first 70 s hold three robots and the target (9
filters), about the run's average of 9.4. ``ratio`` is ``baseline / value`` (the
speed-up). Quick mode times shorter runs for both, scaled the same way, and says so in
the record's ``note``.
"""

from __future__ import annotations

import time
from typing import Any

from encircle_core.sim.scenario import Scenario, load_scenario
from encircle_core.sim.simulate import simulate

NAME = "laser_loop"
TARGET = 700.0


def with_backend(scenario: Scenario, backend: str) -> Scenario:
    """``scenario`` with its localizer implementation set (``localization.filter.backend``)."""
    loc = scenario.localization.model_dump() if scenario.localization is not None else {}
    loc.setdefault("filter", {})["backend"] = backend
    return scenario.replace(localization=loc)


def _wall(duration: float, backend: str) -> float:
    sc = with_backend(load_scenario("paper-fig4"), backend)
    t0 = time.perf_counter()
    simulate(sc, localization="laser", duration=duration)
    return time.perf_counter() - t0


def measure(fast_duration: float, reference_duration: float, quick: bool
            ) -> dict[str, Any]:
    """One ``sim_fig4_laser_700s`` record from runs of the given simulated durations [s]."""
    simulate(load_scenario("paper-fig4"), localization="laser", duration=1.0)  # warm-up
    fast = _wall(fast_duration, "compiled") * TARGET / fast_duration
    ref = _wall(reference_duration, "reference") * TARGET / reference_duration
    scaled = "" if fast_duration == TARGET else f" over {fast_duration:g} s scaled to 700 s"
    note = (f"value: compiled loop{scaled or ' over the full 700 s'}; baseline: reference "
            f"(numpy) loop over {reference_duration:g} s scaled to 700 s"
            + ("; quick mode (shorter runs)" if quick else ""))
    return {"name": "sim_fig4_laser_700s", "value": fast, "unit": "s", "baseline": ref,
            "ratio": ref / fast, "note": note}


def run(quick: bool) -> list[dict[str, Any]]:
    """Full mode: the 700 s run against 70 s of the reference; quick: 35 s against 10 s."""
    if quick:
        return [measure(35.0, 10.0, True)]
    return [measure(TARGET, 70.0, False)]
