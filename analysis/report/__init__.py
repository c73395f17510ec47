"""The report builder behind ``encircle report`` (docs/architecture.md, "Reports" and "Contracts").

Each section is a small module with ``build(ctx) -> SectionResult`` (Markdown plus the
figures it wrote): :mod:`.claims`, :mod:`.paper_figures`, :mod:`.sensing`,
:mod:`.lyapunov`, :mod:`.bench`. :func:`build_report` runs them in order into a temporary
folder, renders ``index.md`` and ``index.html`` (:mod:`.html`) and swaps the folder in.
"""

from analysis.report.build import SECTIONS, BuildResult, ReportError, build_report

__all__ = ["SECTIONS", "BuildResult", "ReportError", "build_report"]
