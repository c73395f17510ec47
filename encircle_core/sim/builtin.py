"""The built-in scenarios: YAML files shipped in ``encircle_core/sim/scenarios``.

A module of its own, light to import (no pydantic, no numpy): ``encircle scenarios`` lists
them without building the scenario schema. :mod:`encircle_core.sim.scenario` parses them.
"""

from __future__ import annotations

import difflib
from importlib import resources

from encircle_core.errors import ConfigError

__all__ = ["builtin_description", "builtin_names", "builtin_text"]


def builtin_names() -> list[str]:
    """Names of the built-in scenarios."""
    root = resources.files("encircle_core.sim") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def builtin_text(name: str) -> str:
    """The YAML text of a built-in scenario.

    Raises
    ------
    ConfigError
        For an unknown name, with the nearest built-in one ("did you mean").
    """
    names = builtin_names()
    if name not in names:
        close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
        hint = f"did you mean {close[0]}? " if close else ""
        raise ConfigError(f"unknown scenario {name!r} ({hint}built-in: {', '.join(names)};"
                          " or give a YAML file)")
    return (resources.files("encircle_core.sim") / "scenarios" / f"{name}.yaml").read_text()


def builtin_description(name: str) -> str:
    """The ``description`` line of a built-in scenario, read without validating it (the
    tests validate every built-in)."""
    import yaml

    data = yaml.safe_load(builtin_text(name))
    return str(data.get("description", "")) if isinstance(data, dict) else ""
