"""``encircle report [--out DIR] [--quick | --full]``: regenerate the whole report.

Writes ``DIR/index.md``, ``DIR/index.html``, ``DIR/figures/*.png``, ``DIR/claims.json`` and
the runs behind the figures (``DIR/runs/``), atomically: a failed build leaves the previous
report intact, prints one line and exits 1. Exit 1 too when a claim check crashed (the
report is written and shows it); 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="regenerate the whole report (Markdown, HTML, figures)")
    p.add_argument("--out", default="reports", metavar="DIR",
                   help="report folder (default: reports)")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true",
                      help="reduced sizes: short runs, few trials, quick benchmarks")
    size.add_argument("--full", action="store_true",
                      help="enlarged studies: fault campaigns of 100 seeds per fault on a "
                           "local Dask cluster (80 min on two cores)")
    p.add_argument("--seed", type=int, default=0, help="base seed of the random draws")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from analysis.report import ReportError, build_report
    from encircle_core.errors import ConfigError

    if args.seed < 0:
        raise ConfigError(f"--seed must be a non-negative integer, not {args.seed}")
    try:
        res = build_report(args.out, quick=args.quick, seed=args.seed,
                           progress=not args.no_progress, full=args.full)
    except ReportError as exc:
        print(f"encircle report: error: {exc} (previous report left as it was)",
              file=sys.stderr)
        return 1
    print(f"wrote {res.out / 'index.html'} and {res.out / 'index.md'} in {res.wall:.0f} s")
    if res.missing:
        print(f"missing inputs (said so in the report): {', '.join(res.missing)}",
              file=sys.stderr)
    if res.errors:
        print(f"crashed: {', '.join(res.errors)}", file=sys.stderr)
        return 1
    return 0
