"""``encircle sil SCENARIO [--lockstep] [--duration S] [--seed N] --out DIR``: the robots'
software in OS processes over Zenoh."""

from __future__ import annotations

import argparse
import math


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sil", help="software in the loop: every robot's agent in its own "
                                   "process over Zenoh, a world process with the sensors")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--lockstep", action="store_true",
                   help="every process steps on the world's clock (the run is reproducible)")
    p.add_argument("--speed", type=float, default=None, metavar="X",
                   help="real time sped up X times (default 1; not with --lockstep)")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="overrides the scenario's duration")
    p.add_argument("--seed", type=int, default=None, help="overrides the scenario's seed")
    p.add_argument("--start-timeout", type=float, default=120.0, metavar="SECONDS",
                   help="how long to wait for every process to appear (default 120)")
    p.add_argument("--step-timeout", type=float, default=30.0, metavar="SECONDS",
                   help="how long to wait for a robot's step before removing it (default 30)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (run.npz, "
                                                                "run.json)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from analysis.commands.simulate import window_line
    from analysis.sil.supervisor import run_sil, supported
    from encircle_core.errors import ConfigError
    from encircle_core.sim.run_arguments import check_run_arguments

    problems = []
    for name in ("duration", "start_timeout", "step_timeout"):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value > 0):
            problems.append(f"--{name.replace('_', '-')} must be a positive number of "
                            f"seconds, not {value}")
    if args.seed is not None and args.seed < 0:
        problems.append(f"--seed must be a non-negative integer, not {args.seed}")
    if args.speed is not None and args.lockstep:
        problems.append("--speed is for the real-time mode; lockstep steps on the world's "
                        "clock")
    elif args.speed is not None and not (math.isfinite(args.speed) and args.speed > 0):
        problems.append(f"--speed must be a positive number, not {args.speed}")
    scenario = None
    seed = args.seed if args.seed is None or args.seed >= 0 else None
    duration = None if problems and args.duration is not None and not (
        math.isfinite(args.duration) and args.duration > 0) else args.duration
    try:
        scenario, seed, duration = check_run_arguments(
            args.scenario, localization="laser", seed=seed, duration=duration,
            backend="compiled", modes=("laser",), backends=("compiled",))
        scenario = scenario.replace(duration=duration, seed=seed)
    except ConfigError as exc:
        problems.extend(str(exc).splitlines())
    if scenario is not None:
        problems.extend(f"sil does not model {p}" for p in supported(scenario))
    if problems:
        raise ConfigError("\n".join(problems))
    speed = None if args.lockstep else (args.speed or 1.0)
    result = run_sil(scenario, speed=speed, start_timeout=args.start_timeout,
                     step_timeout=args.step_timeout)
    npz, js = result.save(args.out)
    print(f"wrote {npz}")
    print(f"wrote {js}")
    for w in result.verdict["windows"]:
        print("  " + window_line(w))
    if speed is not None:
        sil = result.metrics["sil"]
        print(f"real time x{speed:g}: {sil['world_overruns']} of {sil['steps']} steps "
              f"overran; late reports by robot: {sil['late_reports'] or 'none'}")
    print("PASS" if result.verdict["pass"] else "FAIL")
    return 0
