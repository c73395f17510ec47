"""What the notebooks in ``notebooks/`` share: quick mode, HTML tables, figures as PNG
bytes (docs/architecture.md). These return plain strings or bytes, so the notebooks wrap
them in ``IPython.display`` objects and nothing here depends on a notebook kernel. The
tuning notebook's widgets (:mod:`.tuning_app`, with :mod:`.live_figure` and
:mod:`.laser_worker`) are imported from their modules; they run without a kernel too."""

from analysis.notebook_support.display import (
    QUICK_ENV,
    figure_png,
    html_table,
    panel,
    quick_mode,
)

__all__ = ["QUICK_ENV", "figure_png", "html_table", "panel", "quick_mode"]
