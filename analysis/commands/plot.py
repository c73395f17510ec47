"""``encircle plot RUN_DIR [--out DIR]``: trajectories with snapshots and Fig. 5 panels."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="plot a run written by 'encircle simulate'")
    p.add_argument("run_dir", help="folder holding run.npz and run.json")
    p.add_argument("--out", default=None, metavar="DIR", help="default: RUN_DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from analysis.plots import plot_run
    from encircle_core.errors import ConfigError

    d = Path(args.run_dir)
    if not (d / "run.npz").is_file() or not (d / "run.json").is_file():
        raise ConfigError(f"{str(d)!r} holds no run.npz and run.json")
    for path in plot_run(d, args.out):
        print(f"wrote {path}")
    return 0
