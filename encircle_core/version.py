"""The installed version of encircle, from the package metadata (one source: pyproject.toml).

A checkout that was never installed has no metadata; it then reports :data:`UNKNOWN`, a
valid PEP 440 local version that sorts below every release, rather than a guessed number.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["UNKNOWN", "package_version"]

#: The version reported when the ``encircle`` distribution is not installed.
UNKNOWN = "0+unknown"


def package_version(distribution: str = "encircle") -> str:
    """The version of ``distribution`` as installed, or :data:`UNKNOWN` without metadata."""
    try:
        return version(distribution)
    except PackageNotFoundError:
        return UNKNOWN


#: This package's version: what ``ec.__version__`` and ``encircle --version`` report.
__version__: str = package_version()
