"""Section 5: the ``encircle bench`` benchmarks, each against a simpler implementation of
the same work timed in the same run (``ratio`` = speed-up)."""

from __future__ import annotations

import time
from typing import Any

from analysis.report.background import Background, ChildError
from analysis.report.base import Context, SectionResult, cell, missing_note, table

TITLE = "7. Benchmarks"
BUDGET = 60.0  # seconds per group in full mode; beyond it the group's quick mode is shown


def run_group(name: str, quick: bool) -> list[dict[str, Any]]:
    """``analysis.bench`` group ``name`` in quick or full mode (module-level, so that a
    child process can run it)."""
    from analysis.bench import available

    return available()[name].run(quick=quick)


def _records(name: str, quick: bool) -> tuple[list[dict[str, Any]], str]:
    """The group's records and the mode they were measured in. Full mode runs in a child
    process limited to :data:`BUDGET` seconds; past it, quick mode runs instead."""
    if quick:
        return run_group(name, True), "quick mode"
    try:
        return Background(run_group, name, False).result(timeout=BUDGET), "full mode"
    except TimeoutError:
        return (run_group(name, True),
                f"**quick mode**: full mode exceeded the {BUDGET:.0f} s budget")


def build(ctx: Context) -> SectionResult:
    """Run every benchmark module (quick mode in ``--quick``) and tabulate the records.

    Parameters
    ----------
    ctx
        The report being built.

    Returns
    -------
    Markdown with one table per benchmark group; a group that fails is reported as such
    (its error in one line), not dropped.
    """
    from analysis.bench import available

    md = [f"## {TITLE}",
          f"Run in {'quick' if ctx.quick else 'full'} mode (each group limited to "
          f"{BUDGET:.0f} s in full mode, else its quick mode is shown and says so) on "
          "this machine while the report was built, so absolute figures vary from run to "
          "run; `baseline` is a simpler "
          "implementation of the same work measured in the same run and `ratio` is "
          "`value / baseline` (a speed-up for rates; `-` where no baseline runs)."]
    groups = available()
    missing: list[str] = []
    if not groups:
        md.append(missing_note("benchmarks", "no module in `analysis/bench/`."))
        missing.append("bench")
    for name, module in groups.items():
        t0 = time.perf_counter()
        try:
            records, mode = _records(name, ctx.quick)
        except Exception as exc:  # noqa: BLE001 - a failing group is reported, not fatal
            why = cell(exc) if isinstance(exc, ChildError) else \
                f"{type(exc).__name__}: {cell(exc)}"
            md.append(f"### `{name}`")
            md.append(missing_note(f"benchmark `{name}`", f"it raised {why}"))
            missing.append(name)
            continue
        took = time.perf_counter() - t0
        doc = (module.__doc__ or "").strip().split("\n\n")[0]
        md += [f"### `{name}` ({mode}; {took:.1f} s)", " ".join(doc.split()),
               table(("benchmark", "value", "unit", "baseline", "ratio"),
                     [(f"`{r['name']}`", r["value"], r["unit"], r["baseline"],
                       "-" if r["ratio"] is None else f"{r['ratio']:.3g}x")
                      for r in records])]
    return SectionResult("\n\n".join(md), missing=missing)
