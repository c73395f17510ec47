"""``encircle campaign --fault NAME --seeds K --out DIR [--executor processes|dask]
[--scheduler ADDR] [--workers N] [--levels a,b] [--sweep KEY=v1,v2]
[--localization laser|ideal] [--scenario NAME|FILE] [--duration S] [--tol X] [--hold S]``
and ``encircle campaign --list-faults``."""

from __future__ import annotations

import argparse
import math


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help="Monte Carlo campaign: seeded runs with one fault")
    p.add_argument("--fault", help="the fault (see --list-faults)")
    p.add_argument("--list-faults", action="store_true",
                   help="list the faults with their magnitude, default and criteria")
    p.add_argument("--seeds", type=int, metavar="K", help="runs with seeds 0..K-1")
    p.add_argument("--executor", default="processes", help="processes (default) or dask")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="with --executor dask: attach to this scheduler instead of a "
                        "local cluster")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: the machine's cores)")
    p.add_argument("--levels", metavar="A,B,..", help="sweep the fault's magnitude")
    p.add_argument("--sweep", metavar="KEY=V1,V2,..",
                   help="sweep a gain (K_phi) or a dotted scenario key (planner.K_phi)")
    p.add_argument("--localization", default="laser", choices=("laser", "ideal"),
                   help="laser (default) or ideal")
    p.add_argument("--scenario", default="paper-fig4",
                   help="built-in name or YAML file; its own events are dropped")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="seconds per run (default 200)")
    p.add_argument("--tol", type=float, default=None,
                   help="relative band of the success criterion (default: the fault's)")
    p.add_argument("--hold", type=float, default=None, metavar="SECONDS",
                   help="seconds at the end the formation must stay in the band (10)")
    p.add_argument("--out", metavar="DIR")
    p.set_defaults(func=run)


def list_faults() -> str:
    """The ``--list-faults`` table."""
    from analysis.campaign import DEFAULT_HOLD, FAULTS

    lines = []
    for f in FAULTS.values():
        needs = f"; needs scenario key {', '.join(f.needs)}" if f.needs else ""
        lines += [f"{f.name}: {f.description}{needs}",
                  f"  magnitude: {f.magnitude} [{f.unit}], default {f.default:g}",
                  f"  success: radius, spacing and phase gaps within {f.tol:g} (relative) of "
                  f"R, 2R sin(pi/n), 2 pi/n over the last {DEFAULT_HOLD:g} s",
                  "  recovery time: from the fault (t = 0 for faults present from the "
                  "start) to the start of the final in-band stretch"]
    return "\n".join(lines)


def _finite(name: str, value: float | None, low: float = 0.0) -> None:
    from encircle_core.errors import ConfigError

    if value is not None and not (math.isfinite(value) and value > low):
        raise ConfigError(f"--{name} must be a number greater than {low:g}, not {value}")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from encircle_core.errors import ConfigError

    if args.list_faults:
        print(list_faults())
        return 0
    for flag in ("fault", "seeds", "out"):
        if getattr(args, flag) is None:
            raise ConfigError(f"--{flag} is required (or give --list-faults)")
    from analysis.campaign import DEFAULT_HOLD, campaign_base, get_fault, plan, run_campaign
    from analysis.campaign.io import write_outputs
    from analysis.campaign.sweep import parse_sweep, parse_values
    from encircle_core.sim.scenario import load_scenario

    if args.seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, not {args.seeds}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be at least 1, not {args.workers}")
    _finite("duration", args.duration)
    _finite("hold", args.hold)
    if args.tol is not None and not (math.isfinite(args.tol) and 0 < args.tol < 1):
        raise ConfigError(f"--tol must be in (0, 1), not {args.tol}")
    if args.scheduler is not None and args.executor != "dask":
        raise ConfigError("--scheduler needs --executor dask")
    if args.executor not in ("processes", "dask"):
        raise ConfigError(f"unknown executor {args.executor!r} (processes or dask)")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} exists and is not a directory")
    fault = get_fault(args.fault)
    levels = None if args.levels is None else parse_values(args.levels, "--levels")
    sweep = None if args.sweep is None else parse_sweep(args.sweep)
    sc = load_scenario(args.scenario)
    base = campaign_base(sc, args.duration)
    hold = DEFAULT_HOLD if args.hold is None else args.hold
    tasks = plan(base, fault.name, range(args.seeds), levels=levels, sweep=sweep,
                 localization=args.localization, tol=args.tol, hold=hold)
    rows, timings = run_campaign(tasks, executor=args.executor, workers=args.workers,
                                 scheduler=args.scheduler, progress=True)
    meta = {"scenario": sc.name, "seeds": args.seeds, "localization": args.localization,
            "duration_s": base["duration"], "tol": tasks[0].tol, "hold_s": hold,
            "sweep_key": None if sweep is None else sweep[0]}
    paths = write_outputs(out, rows, fault, meta, timings)
    for r in sorted({(t.level, t.sweep_value) for t in tasks}, key=lambda x: (x[0], x[1] or 0)):
        sel = [row for row in rows if (row["level"], row["sweep_value"]) == r]
        ok = [row for row in sel if row["success"]]
        rec = sorted(row["recovery_time"] for row in ok)
        med = f", median recovery {rec[len(rec) // 2]:.1f} s" if rec else ""
        what = f"level {r[0]:g} {fault.unit}" + ("" if r[1] is None else
                                                 f", {sweep[0]}={r[1]:g}")
        print(f"{fault.name} ({what}): {len(ok)}/{len(sel)} recovered{med}")
    print(f"wrote {paths['results']} (and summary.json, timings.json, campaign.png)")
    return 0
