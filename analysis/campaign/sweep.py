"""``--levels`` and ``--sweep`` values: parsing, and setting a swept key in a scenario.

A sweep key is a dotted scenario key (``planner.K_phi``, ``radio.range``, ``duration``) or
a gain's bare name (``K_phi``, ``Kp``: looked up in ``planner`` then ``tracker``). Every
value is validated by the scenario model before any run starts.
"""

from __future__ import annotations

import copy
import math
from typing import Any

from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import PlannerConfig, TrackerConfig, scenario_from_dict

GAIN_SECTIONS = (("planner", PlannerConfig), ("tracker", TrackerConfig))


def parse_values(text: str, what: str) -> list[float]:
    """``"a,b,c"`` -> floats, each finite, no duplicates; ``what`` names the option."""
    out = []
    for part in text.split(","):
        try:
            v = float(part)
        except ValueError:
            raise ConfigError(f"{what}: {part.strip()!r} is not a number") from None
        if not math.isfinite(v):
            raise ConfigError(f"{what}: {part.strip()!r} is not a finite number")
        out.append(v)
    if len(set(out)) != len(out):
        raise ConfigError(f"{what}: a value is repeated in {text!r}")
    return out


def parse_sweep(text: str) -> tuple[str, list[float]]:
    """``"KEY=v1,v2"`` -> (dotted key, values)."""
    key, sep, values = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError(f"sweep {text!r} is not KEY=v1,v2,...")
    return resolve_key(key.strip()), parse_values(values, f"sweep {key.strip()}")


def resolve_key(key: str) -> str:
    """A bare gain name -> its dotted scenario key; dotted keys unchanged."""
    if "." in key:
        return key
    for section, model in GAIN_SECTIONS:
        if key in model.model_fields:
            return f"{section}.{key}"
    return key


def set_key(data: dict[str, Any], dotted: str, value: float) -> dict[str, Any]:
    """``data`` with ``dotted`` set to ``value`` (an int where the value is whole and the
    key holds ints, as the strict scenario model wants)."""
    *head, last = dotted.split(".")
    node = data
    for k in head:
        if not isinstance(node, dict) or not isinstance(node.get(k, {}), dict):
            raise ConfigError(f"sweep key {dotted!r}: {k!r} is not a section")
        node = node.setdefault(k, {})
    old = node.get(last)
    node[last] = int(value) if isinstance(old, int) and not isinstance(old, bool) \
        and value == int(value) else value
    return data


def check_sweep(base: dict[str, Any], dotted: str, values: list[float]) -> None:
    """Validate the base scenario with each swept value (one ConfigError for the first bad
    one, naming the key and value)."""
    for v in values:
        try:
            scenario_from_dict(set_key(copy.deepcopy(base), dotted, v), origin="sweep")
        except ConfigError as exc:
            first = str(exc).splitlines()[0].removeprefix("sweep: ")
            raise ConfigError(f"sweep {dotted}={v:g}: {first}") from None
