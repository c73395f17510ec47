"""``encircle simulate SCENARIO [--out DIR] [--localization laser|ideal] [--seed N]
[--duration S] [--gains FILE.json] [--plot] [--check] [--tolerance T]
[--allow-unstable-dt]``."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="run a scenario (built-in name or YAML file)")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default runs/<scenario name>)")
    p.add_argument("--localization", default=None, choices=("laser", "ideal"),
                   help="overrides the scenario's localization.mode (default laser): "
                        "laser: on-board laser, detector and mutual localization; "
                        "ideal: every robot knows its true pose about the target")
    p.add_argument("--seed", type=int, default=None, help="overrides the scenario's seed")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="overrides the scenario's duration")
    p.add_argument("--gains", default=None, metavar="FILE.json",
                   help="apply the gains of a file written by `encircle design`")
    p.add_argument("--plot", action="store_true",
                   help="also write the trajectory and Fig. 5 plots into DIR")
    p.add_argument("--check", action="store_true",
                   help="exit with status 1 when a steady-state window fails its tolerance")
    p.add_argument("--tolerance", default=None, metavar="T",
                   help="relative tolerance of every quantity (e.g. 0.03), or per quantity: "
                        "target_distance=..,consecutive_distance=..,angular_speed=.. "
                        "(default: 2%% ideal; 5%%, 5%%, 10%% laser)")
    p.add_argument("--allow-unstable-dt", action="store_true",
                   help="run a dt outside the sampled-data stability bound (a warning "
                        "instead of a refusal)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from analysis.dt_bound import unstable_dt_message
    from encircle_core.errors import ConfigError
    from encircle_core.sim.metrics_verdict import parse_tolerances
    from encircle_core.sim.scenario import load_scenario
    from encircle_core.sim.simulate import simulate

    problems = []
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        problems.append(f"--duration must be a positive number of seconds, not {args.duration}")
    if args.seed is not None and args.seed < 0:
        problems.append(f"--seed must be a non-negative integer, not {args.seed}")
    tolerances = None
    if args.tolerance is not None:
        try:
            tolerances = parse_tolerances(args.tolerance)
        except ConfigError as exc:
            problems.extend(f"--{line}" for line in str(exc).splitlines())
    if problems:
        raise ConfigError("\n".join(problems))
    scenario = load_scenario(args.scenario)
    if args.gains is not None:
        from analysis.design.gainsfile import load_gains

        scenario = scenario.with_gains(**load_gains(args.gains))
    unstable = unstable_dt_message(scenario)
    if unstable is not None and not args.allow_unstable_dt:
        raise ConfigError(f"{unstable}; lower dt, or pass --allow-unstable-dt to run it anyway")
    if unstable is not None:
        _warn(unstable)
    mode = args.localization or scenario.localization.mode
    if scenario.reference_only and mode == "laser":
        _note("reference_only: the robots ride their references, which need no sensing; "
              "the run is the ideal one")
    result = simulate(scenario, localization=mode, seed=args.seed,
                      duration=args.duration)
    if tolerances is not None:
        result.judge(tolerances)
    out = args.out or f"runs/{scenario.name}"
    npz, js = result.save(out)
    print(f"wrote {npz}")
    print(f"wrote {js}")
    for w in result.verdict["windows"]:
        print("  " + window_line(w))
    for text in result.verdict["warnings"]:
        _warn(text)
    print("PASS" if result.verdict["pass"] else "FAIL",
          f"({result.localization} tolerances:",
          ", ".join(f"{q} {t * 100:g}%" for q, t in result.verdict["tolerances"].items()) + ")")
    if args.plot:
        from analysis.plots import plot_run

        for path in plot_run(out):
            print(f"wrote {path}")
    return 1 if args.check and not result.verdict["pass"] else 0


_SHORT = {"target_distance": "|rho-R|/R", "consecutive_distance": "gap err",
          "angular_speed": "speed err"}


def window_line(w: dict[str, Any]) -> str:
    """``PASS t 170-200 s, n=3, |rho-R|/R<=0.31% (5%), ...``: one window's verdict."""
    parts = [f"t {w['start']:.0f}-{w['end']:.0f} s", f"n={w['n']}"]
    for q, v in w["quantities"].items():
        err = "n/a" if v["max_rel_err"] is None else f"{v['max_rel_err']:.2%}"
        parts.append(f"{_SHORT[q]}<={err} ({v['tolerance'] * 100:g}%)")
    return ("PASS " if w["pass"] else "FAIL ") + ", ".join(parts)


def _warn(text: str) -> None:
    print(f"encircle simulate: warning: {text}", file=sys.stderr)


def _note(text: str) -> None:
    print(f"encircle simulate: note: {text}", file=sys.stderr)
