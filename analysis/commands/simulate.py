"""``encircle simulate SCENARIO [--out DIR] [--localization laser|ideal] [--seed N]
[--duration S] [--gains FILE.json] [--plot]``."""

from __future__ import annotations

import argparse
import math


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="run a scenario (built-in name or YAML file)")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default runs/<scenario name>)")
    p.add_argument("--localization", default="laser", choices=("laser", "ideal"),
                   help="laser: on-board laser, detector and mutual localization (default); "
                        "ideal: every robot knows its true pose about the target")
    p.add_argument("--seed", type=int, default=None, help="overrides the scenario's seed")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="overrides the scenario's duration")
    p.add_argument("--gains", default=None, metavar="FILE.json",
                   help="apply the gains of a file written by `encircle design`")
    p.add_argument("--plot", action="store_true",
                   help="also write the trajectory and Fig. 5 plots into DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from encircle_core.errors import ConfigError
    from encircle_core.sim.scenario import load_scenario
    from encircle_core.sim.simulate import simulate

    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ConfigError(f"--duration must be a positive number of seconds, "
                          f"not {args.duration}")
    if args.seed is not None and args.seed < 0:
        raise ConfigError(f"--seed must be a non-negative integer, not {args.seed}")
    scenario = load_scenario(args.scenario)
    if args.gains is not None:
        from analysis.design.gainsfile import load_gains

        scenario = scenario.with_gains(**load_gains(args.gains))
    result = simulate(scenario, localization=args.localization, seed=args.seed,
                      duration=args.duration)
    out = args.out or f"runs/{scenario.name}"
    npz, js = result.save(out)
    print(f"wrote {npz}")
    print(f"wrote {js}")
    for w in result.metrics["windows"]:
        parts = [f"t {w['start']:.0f}-{w['end']:.0f} s", f"n={w['n']}",
                 f"|rho-R|/R<={w['target_distance_max_rel_err']:.2%}"]
        if "consecutive_distance_max_rel_err" in w:
            parts.append(f"gap err<={w['consecutive_distance_max_rel_err']:.2%}")
        parts.append(f"speed err<={w['angular_speed_max_rel_err']:.2%}")
        print("  " + ", ".join(parts))
    if args.plot:
        from analysis.plots import plot_run

        for path in plot_run(out):
            print(f"wrote {path}")
    return 0
