"""The arguments of :func:`encircle_core.sim.simulate.simulate`, checked in one pass: each
wrong one is a line of one :class:`~encircle_core.errors.ConfigError` (a wrong type too,
never a ``TypeError`` from deep inside the run)."""

from __future__ import annotations

import math
import operator
import os
from collections.abc import Sequence
from typing import Any, NamedTuple

from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import Scenario, load_scenario

__all__ = ["RunArguments", "check_run_arguments"]


class RunArguments(NamedTuple):
    """The checked arguments: the scenario (loaded when given by name or path), the seed
    and the duration in effect (the scenario's own where not overridden)."""

    scenario: Scenario
    seed: int
    duration: float


def check_run_arguments(scenario: Any, *, localization: Any, seed: Any, duration: Any,
                        backend: Any, modes: Sequence[str],
                        backends: Sequence[str]) -> RunArguments:
    """Check every argument and load a scenario given by name or path.

    Raises
    ------
    ConfigError
        One line per wrong argument: a scenario that is neither a :class:`Scenario` nor a
        name or path (or whose file is invalid), a localization (None: the scenario's
        ``localization.mode``) or backend not in ``modes`` / ``backends``, a seed that is
        not a non-negative integer, a duration that is not a positive finite number of
        seconds.
    """
    lines = []
    if isinstance(scenario, str | os.PathLike):
        try:
            scenario = load_scenario(scenario)
        except ConfigError as exc:
            lines += str(exc).splitlines()
    elif not isinstance(scenario, Scenario):
        lines.append(f"scenario must be a Scenario, a built-in name or a YAML path, not "
                     f"{type(scenario).__name__}")
    for name, value, choices in (("localization", localization, modes),
                                 ("backend", backend, backends)):
        if name == "localization" and value is None:  # the scenario's own mode
            continue
        if not (isinstance(value, str) and value in choices):
            lines.append(f"unknown {name} {value!r} (choose from {', '.join(choices)})")
    checked_seed = _whole(seed)
    if seed is not None and (checked_seed is None or checked_seed < 0):
        lines.append(f"seed must be a non-negative integer, not {seed!r}")
    checked_duration = _seconds(duration)
    if duration is not None and checked_duration is None:
        lines.append(f"duration must be a positive finite number of seconds, not {duration!r}")
    if lines:
        raise ConfigError("\n".join(lines))
    return RunArguments(scenario, scenario.seed if seed is None else checked_seed,
                        scenario.duration if duration is None else checked_duration)


def _whole(value: Any) -> int | None:
    """``value`` as an int when it is an integer (a Python or numpy one, not a bool)."""
    if isinstance(value, bool):
        return None
    try:
        return operator.index(value)
    except TypeError:
        return None


def _seconds(value: Any) -> float | None:
    """``value`` as a float when it is a positive finite real number (not a bool)."""
    if isinstance(value, bool) or isinstance(value, str | bytes):
        return None
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        return None
    return seconds if math.isfinite(seconds) and seconds > 0 else None
