"""Validation of designed gains by simulation: the scenario run with its own
("hand-picked") and with the designed gains, up to its first event, and the settle times
and peak wheel speeds of both (:mod:`analysis.design.settle`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from analysis.design.settle import peak_wheel_speed, settle_times
from encircle_core.sim.run import Run
from encircle_core.sim.scenario import Scenario
from encircle_core.sim.simulate import simulate

__all__ = ["compare_gains", "first_event_time", "validation_summary"]


def first_event_time(scenario: Scenario) -> float:
    """The time of the scenario's first event after t = 0 (its duration if none)."""
    times = [e.time for e in scenario.events if e.time > 0]
    return min([*times, scenario.duration])


def compare_gains(scenario: Scenario, gains: Mapping[str, float], *,
                  duration: float | None = None, localization: str = "ideal",
                  seed: int | None = None) -> dict[str, Run]:
    """Simulate ``scenario`` with its own gains (``"hand-picked"``) and with ``gains``
    (``"designed"``), for ``duration`` seconds (default: up to the first event)."""
    T = first_event_time(scenario) if duration is None else duration
    return {"hand-picked": simulate(scenario, duration=T, localization=localization,
                                    seed=seed),
            "designed": simulate(scenario.with_gains(**gains), duration=T,
                                 localization=localization, seed=seed)}


def validation_summary(runs: Mapping[str, Run], band: float = 0.02) -> dict[str, Any]:
    """Per run: settle times (:func:`settle_times`), peak wheel speed before the first
    event and the limit; plus ``"designed_sooner"`` when both labels are present."""
    out: dict[str, Any] = {}
    for label, run in runs.items():
        out[label] = {**settle_times(run, band),
                      "peak_wheel_speed": peak_wheel_speed(run),
                      "max_wheel_speed": run.scenario.robot.max_wheel_speed,
                      "localization": run.localization,
                      "duration": run.scenario.duration}
    if {"designed", "hand-picked"} <= set(out):
        a, b = out["designed"]["settle_time"], out["hand-picked"]["settle_time"]
        out["designed_sooner"] = a is not None and (b is None or a < b)
    return out
