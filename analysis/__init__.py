"""analysis: numeric studies, figures, the report builder and the ``encircle`` command,
built on :mod:`encircle_core` and :mod:`proofs` (docs/architecture.md).

``from analysis import plot_run`` loads the plotting module on first use, so that the
command line starts without matplotlib.
"""

from __future__ import annotations

from encircle_core.lazy import lazy_exports

_EXPORTS: dict[str, str] = {"plot_run": "analysis.plots"}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
