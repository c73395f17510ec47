"""Errors that mean "bad input", reported to the user as one line with exit status 2."""


class ConfigError(ValueError):
    """Invalid scenario, gains or command-line input; the message names the problem."""
