"""``encircle campaign --fault NAME [--fault NAME ...] --seeds K --out DIR [--first-seed S]
[--resume] [--executor processes|dask] [--scheduler ADDR] [--workers N] [--levels a,b]
[--sweep KEY=v1,v2] [--localization laser|ideal] [--scenario NAME|FILE] [--duration S]
[--tol X] [--hold S]`` and ``encircle campaign --list-faults``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

DEFAULT_SCENARIO = "paper-fig4"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help="Monte Carlo campaign: seeded runs with one fault")
    p.add_argument("--fault", action="append", metavar="NAME",
                   help="the fault to inject (see --list-faults); repeat it to run several "
                        "campaigns, each in DIR/NAME/")
    p.add_argument("--list-faults", action="store_true",
                   help="list the faults with their magnitude, default and criteria")
    p.add_argument("--seeds", type=int, metavar="K", help="runs per level, seeds S..S+K-1")
    p.add_argument("--first-seed", type=int, default=0, metavar="S",
                   help="the first seed (default 0); --first-seed S --seeds 1 re-runs seed S")
    p.add_argument("--out", metavar="DIR",
                   help="folder for results.csv, summary.json, timings.json, campaign.png "
                        "and the per-run files seeds/*.json")
    p.add_argument("--resume", action="store_true",
                   help="continue the campaign in --out: runs already there are kept, not "
                        "run again (refused if DIR was made with other arguments)")
    p.add_argument("--executor", default="processes", help="processes (default) or dask")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="with --executor dask: attach to this scheduler (tcp://host:port) "
                        "instead of a local cluster")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: the machine's cores)")
    p.add_argument("--levels", metavar="A,B,..", help="sweep the fault's magnitude")
    p.add_argument("--sweep", metavar="KEY=V1,V2,..",
                   help="sweep a gain (K_phi) or a dotted scenario key (planner.K_phi)")
    p.add_argument("--localization", default="laser", choices=("laser", "ideal"),
                   help="laser (default) or ideal")
    p.add_argument("--scenario", default=None, metavar="NAME|FILE",
                   help="built-in name or YAML file, run with its own events and duration "
                        "(the fault's events are added); default: paper-fig4 without its "
                        "events, 200 s")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="seconds per run (default 200, or the --scenario's own)")
    p.add_argument("--tol", type=float, default=None,
                   help="relative band of the success criterion (default: the fault's)")
    p.add_argument("--hold", type=float, default=None, metavar="SECONDS",
                   help="seconds at the end the formation must stay in the band (10)")
    p.set_defaults(func=run)


def list_faults() -> str:
    """The ``--list-faults`` table."""
    from analysis.campaign import DEFAULT_HOLD, FAULTS

    lines = []
    for f in FAULTS.values():
        sets = f"; sets {', '.join(k.replace('.0.', '[].') for k in f.needs)} in each run" \
            if f.needs else ""
        lines += [f"{f.name}: {f.description}{sets}",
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


def _check_flags(args: argparse.Namespace) -> list[str]:
    """The flags' own checks; returns the fault names (each once)."""
    from analysis.campaign import get_fault
    from encircle_core.errors import ConfigError

    for flag in ("fault", "seeds", "out"):
        if getattr(args, flag) is None:
            raise ConfigError(f"--{flag} is required (or give --list-faults)")
    faults = [get_fault(name).name for name in args.fault]
    twice = sorted({f for f in faults if faults.count(f) > 1})
    if twice:
        raise ConfigError(f"--fault {twice[0]} is given twice")
    if len(faults) > 1 and args.levels is not None:
        raise ConfigError("--levels applies to one --fault (the faults' magnitudes differ)")
    if args.seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, not {args.seeds}")
    if args.first_seed < 0:
        raise ConfigError(f"--first-seed must be 0 or more, not {args.first_seed}")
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
    return faults


def run(args: argparse.Namespace) -> int:
    if args.list_faults:
        print(list_faults())
        return 0
    faults = _check_flags(args)
    from analysis.campaign import DEFAULT_HOLD, campaign_base, get_fault, plan
    from analysis.campaign.resume import SeedStore
    from analysis.campaign.sweep import parse_sweep, parse_values
    from encircle_core.sim.scenario import load_scenario

    levels = None if args.levels is None else parse_values(args.levels, "--levels")
    sweep = None if args.sweep is None else parse_sweep(args.sweep)
    keep = args.scenario is not None
    sc = load_scenario(args.scenario if keep else DEFAULT_SCENARIO)
    base = campaign_base(sc, args.duration, keep_events=keep)
    hold = DEFAULT_HOLD if args.hold is None else args.hold
    out = Path(args.out)
    jobs = []  # every fault planned and its folder checked before anything runs
    for name in faults:
        tasks = plan(base, name, range(args.first_seed, args.first_seed + args.seeds),
                     levels=levels, sweep=sweep, localization=args.localization,
                     tol=args.tol, hold=hold)
        store = SeedStore(out / name if len(faults) > 1 else out, tasks)
        store.check(args.resume)
        jobs.append((get_fault(name), tasks, store))
    n_events = len(sc.events)
    if keep:
        print(f"scenario {sc.name}: run with its {n_events} event(s), {base['duration']:g} s;"
              " the fault's own events are added to them" if n_events else
              f"scenario {sc.name}: {base['duration']:g} s, no events of its own")
    for fault, tasks, store in jobs:
        _one_campaign(args, fault, tasks, store, sc.name, base, sweep, hold)
    return 0


def _one_campaign(args: argparse.Namespace, fault: Any, tasks: list, store: Any, name: str,
                  base: dict[str, Any], sweep: tuple[str, list[float]] | None,
                  hold: float) -> None:
    from analysis.campaign import run_campaign
    from analysis.campaign.io import write_outputs

    rows, timings = run_campaign(tasks, executor=args.executor, workers=args.workers,
                                 scheduler=args.scheduler, progress=True, store=store)
    if timings["resumed"]:
        print(f"{fault.name}: {timings['resumed']} of {len(tasks)} runs taken from "
              f"{store.seeds_dir}, {len(timings['computed'])} run now")
    meta = {"scenario": name, "seeds": args.seeds, "first_seed": args.first_seed,
            "localization": args.localization, "duration_s": base["duration"],
            "tol": tasks[0].tol, "hold_s": hold,
            "sweep_key": None if sweep is None else sweep[0]}
    paths = write_outputs(store.out, rows, fault, meta, timings)
    for r in sorted({(t.level, t.sweep_value) for t in tasks}, key=lambda x: (x[0], x[1] or 0)):
        sel = [row for row in rows if (row["level"], row["sweep_value"]) == r]
        ok = [row for row in sel if row["success"]]
        rec = sorted(row["recovery_time"] for row in ok)
        med = f", median recovery {rec[len(rec) // 2]:.1f} s" if rec else ""
        what = f"level {r[0]:g} {fault.unit}" + ("" if r[1] is None else
                                                 f", {sweep[0]}={r[1]:g}")
        print(f"{fault.name} ({what}): {len(ok)}/{len(sel)} recovered{med}")
    print(f"wrote {paths['results']} (and summary.json, timings.json, campaign.png)")
