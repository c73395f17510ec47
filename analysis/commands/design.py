"""``encircle design SCENARIO [--out gains.json] [--quick] [--horizon S]
[--max-turn-rate W] [--objective band|itse] [--max-iter N]``: gains by multiple shooting and IPOPT
(:mod:`analysis.design`).

Exit status: 0 when IPOPT converged and the file is written; 2 for bad input (one line);
1 when IPOPT did not converge (one line with its status; no file is written).
"""

from __future__ import annotations

import argparse
import math
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("design", help="design planner and tracker gains (casadi + IPOPT)")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--out", default="gains.json", metavar="FILE",
                   help="where to write the gains (default gains.json)")
    p.add_argument("--quick", action="store_true",
                   help="coarser grid: the loop at 4 dt over the first 60 s")
    p.add_argument("--horizon", type=float, default=None, metavar="SECONDS",
                   help="design horizon (default: up to the first event)")
    p.add_argument("--max-turn-rate", type=float, default=math.pi, metavar="RAD_PER_S",
                   help="turn-rate limit (default pi rad/s)")
    p.add_argument("--objective", default="band", choices=("band", "itse"),
                   help="smoothed time outside the 2%% band (default) or ITSE")
    p.add_argument("--max-iter", type=int, default=300, metavar="N",
                   help="IPOPT iteration limit (default 300)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from analysis.design.gainsfile import save_gains
    from analysis.design.optimize import DesignError, DesignOptions, design_gains
    from encircle_core.errors import ConfigError
    from encircle_core.sim.scenario import load_scenario

    if args.max_iter < 1:
        raise ConfigError(f"--max-iter must be a positive integer, not {args.max_iter}")
    for flag, val in (("--horizon", args.horizon), ("--max-turn-rate", args.max_turn_rate)):
        if val is not None and not (math.isfinite(val) and val > 0):
            raise ConfigError(f"{flag} must be a positive number, not {val}")
    scenario = load_scenario(args.scenario)
    opts = DesignOptions.quick(scenario) if args.quick else DesignOptions()
    opts = replace(opts, max_turn_rate=args.max_turn_rate, max_iter=args.max_iter,
                   objective=args.objective)
    if args.horizon is not None:
        opts = replace(opts, horizon=args.horizon)
    try:
        start = None
        if not args.quick:  # warm start from the coarse grid
            start = design_gains(scenario, replace(DesignOptions.quick(scenario),
                                                   max_turn_rate=args.max_turn_rate,
                                                   objective=args.objective)).gains
        result = design_gains(scenario, opts, start=start)
    except DesignError as exc:
        print(f"encircle design: {exc}", file=sys.stderr)
        return 1
    path = save_gains(args.out, result.to_json())
    s = result.solver
    g = ", ".join(f"{k}={v:.4g}" for k, v in result.gains.items())
    settle = result.predicted["settle_time"]
    print(f"IPOPT {s['return_status']} in {s['iterations']} iterations, {s['time_s']:.1f} s")
    print(f"gains: {g}")
    print(f"objective {result.objective:.4g} (scenario's gains: {result.objective_start:.4g});"
          f" predicted settle time to 2%: "
          f"{'not settled' if settle is None else f'{settle:.1f} s'}")
    print(f"wrote {path}")
    return 0
