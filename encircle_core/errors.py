"""Errors by kind (docs/architecture.md, "Errors by kind"): :class:`ConfigError` is bad
input (one line per problem, exit status 2 in the CLI); :class:`SimulationError` a run that
cannot go on (exit status 1)."""

__all__ = ["ConfigError", "SimulationError", "require_positive"]


class ConfigError(ValueError):
    """Invalid scenario, gains or command-line input; the message names the problem."""


def require_positive(owner: str, obj: object, names: tuple[str, ...]) -> None:
    """Raise :class:`ConfigError` unless every ``obj.<name>`` is a positive finite number."""
    import math

    for name in names:
        value = getattr(obj, name)
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not (ok and math.isfinite(value) and value > 0):
            raise ConfigError(f"{owner} {name} must be a positive finite number, "
                              f"not {value!r}")


class SimulationError(RuntimeError):
    """A run cannot go on (e.g. a robot reached the target, where its polar coordinates are
    undefined); the message says when and why."""
