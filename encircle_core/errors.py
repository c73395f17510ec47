"""Errors by kind (docs/architecture.md, "Errors by kind"): :class:`ConfigError` is bad
input (one line per problem, exit status 2 in the CLI); :class:`SimulationError` a run that
cannot go on (exit status 1)."""

__all__ = ["ConfigError", "SimulationError"]


class ConfigError(ValueError):
    """Invalid scenario, gains or command-line input; the message names the problem."""


class SimulationError(RuntimeError):
    """A run cannot go on (e.g. a robot reached the target, where its polar coordinates are
    undefined); the message says when and why."""
