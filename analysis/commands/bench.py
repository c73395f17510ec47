"""``encircle bench [--only NAME] [--json PATH] [--quick] [--against REV]``."""

from __future__ import annotations

import argparse

from analysis.io import write_json_atomic
from encircle_core.errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run benchmarks against in-process baselines")
    p.add_argument("--only", metavar="NAME", help="run one benchmark group")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON")
    p.add_argument("--quick", action="store_true", help="fewer sizes and repeats (tests)")
    p.add_argument("--against", metavar="REV",
                   help="laser_loop only: also time `encircle simulate paper-fig4` of this "
                        "checkout against git revision REV's, each in a subprocess")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from analysis.bench import available

    groups = available()
    if args.only is not None and args.only not in groups:
        names = ", ".join(sorted(groups)) or "none"
        raise ConfigError(f"unknown benchmark {args.only!r} (available: {names})")
    if args.against is not None and args.only != "laser_loop":
        raise ConfigError("--against applies to the laser_loop benchmark: add --only laser_loop")
    selected = [args.only] if args.only else sorted(groups)
    results = []
    for name in selected:
        extra = {} if args.against is None else {"against": args.against}
        for rec in groups[name].run(quick=args.quick, **extra):
            results.append(rec)
            ratio = f"{rec['ratio']:.1f}x" if rec["ratio"] is not None else "-"
            base = f"{rec['baseline']:.4g}" if rec["baseline"] is not None else "-"
            print(f"{rec['name']:<40} {rec['value']:>12.4g} {rec['unit']:<16} "
                  f"baseline {base:>10}  ratio {ratio}")
    if args.json:
        write_json_atomic(args.json, {"benchmarks": results})
        print(f"wrote {args.json}")
    return 0
