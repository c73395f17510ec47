"""analysis: numeric studies, figures, the report builder and the ``encircle`` command,
built on :mod:`encircle_core` and :mod:`proofs` (docs/architecture.md).

``from analysis import plot_run`` loads the plotting module on first use, so that the
command line starts without matplotlib.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {"plot_run": "analysis.plots"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'analysis' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
