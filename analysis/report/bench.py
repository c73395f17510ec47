"""Section 5: the ``encircle bench`` benchmarks, each against a simpler implementation of
the same work timed in the same run (``ratio`` = speed-up)."""

from __future__ import annotations

import time

from analysis.report.base import Context, SectionResult, cell, missing_note, table

TITLE = "5. Benchmarks"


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
          f"Run in {'quick' if ctx.quick else 'full'} mode on this machine while the report "
          "was built, so absolute figures vary from run to run; `baseline` is a simpler "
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
            records = module.run(quick=ctx.quick)
        except Exception as exc:  # noqa: BLE001 - a failing group is reported, not fatal
            md.append(f"### `{name}`")
            md.append(missing_note(f"benchmark `{name}`",
                                   f"it raised {type(exc).__name__}: {cell(exc)}"))
            missing.append(name)
            continue
        took = time.perf_counter() - t0
        doc = (module.__doc__ or "").strip().split("\n\n")[0]
        md += [f"### `{name}` ({took:.1f} s)", " ".join(doc.split()),
               table(("benchmark", "value", "unit", "baseline", "ratio"),
                     [(f"`{r['name']}`", r["value"], r["unit"], r["baseline"],
                       "-" if r["ratio"] is None else f"{r['ratio']:.3g}x")
                      for r in records])]
    return SectionResult("\n\n".join(md), missing=missing)
