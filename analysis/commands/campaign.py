"""``encircle campaign --fault NAME --seeds K [--executor processes|dask] --out DIR
[--scenario NAME|FILE] [--duration S]``."""

from __future__ import annotations

import argparse
import math


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help="Monte Carlo campaign: seeded runs with one fault")
    p.add_argument("--fault", required=True, help="kidnap | join | short-radio")
    p.add_argument("--seeds", type=int, required=True, metavar="K", help="runs 0..K-1")
    p.add_argument("--executor", default="processes", help="processes (default) or dask")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--scenario", default="paper-fig4",
                   help="built-in name or YAML file; its own events are dropped")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS")
    p.add_argument("--tol", type=float, default=0.02, help="recovery band (relative)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from analysis.campaign import results_csv, run_campaign, strip_events
    from encircle_core.errors import ConfigError
    from encircle_core.io import write_atomic
    from encircle_core.sim.scenario import load_scenario, scenario_from_dict

    if args.seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, not {args.seeds}")
    if args.workers < 1:
        raise ConfigError(f"--workers must be at least 1, not {args.workers}")
    if not (math.isfinite(args.tol) and 0 < args.tol < 1):
        raise ConfigError(f"--tol must be in (0, 1), not {args.tol}")
    sc = load_scenario(args.scenario)
    if args.duration is not None:
        if not (math.isfinite(args.duration) and args.duration > 0):
            raise ConfigError(f"--duration must be a positive number, not {args.duration}")
        data = strip_events(sc.model_dump(mode="json"))
        data["duration"] = args.duration
        sc = scenario_from_dict(data, origin=args.scenario)
    rows = run_campaign(sc, args.fault, range(args.seeds), executor=args.executor,
                        workers=args.workers, tol=args.tol, progress=True)
    path = write_atomic(Path(args.out) / "results.csv",
                        lambda fh: fh.write(results_csv(rows).encode()))
    ok = sum(r["success"] for r in rows)
    rec = [r["recovery_time"] for r in rows if r["success"]]
    med = f", median recovery {sorted(rec)[len(rec) // 2]:.1f} s" if rec else ""
    print(f"{args.fault}: {ok}/{len(rows)} recovered{med}")
    print(f"wrote {path}")
    return 0
