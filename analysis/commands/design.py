"""``encircle design SCENARIO [--out gains.json] [--quick] [--nominal] [--noise measured|P,H]
[--weight W] [--pareto K] [--validate SEEDS [--workers N] [--executor processes|dask]
[--check]] [--quiet] ...``: gains by multiple shooting and IPOPT for the loop the scenario
describes (:mod:`analysis.design.robust`), optionally a Pareto front and a validation in
the laser loop (:mod:`analysis.design.laser_validation`).

Files: the gains at ``--out``; beside it, with ``--pareto``, ``STEM-pareto.json`` and
``STEM-pareto.png``; with ``--validate``, ``STEM-validation.json`` and
``STEM-validation.png`` (all atomic).

Exit status: 0 when IPOPT converged and the files are written; 2 for bad input (one line
per problem, nothing written); 1 when IPOPT did not converge, or with ``--check`` when the
validation's verdict is FAIL.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("design", help="design planner and tracker gains (casadi + IPOPT)")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--out", default="gains.json", metavar="FILE",
                   help="where to write the gains (default gains.json); the Pareto and "
                        "validation files go beside it")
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
    p.add_argument("--nominal", action="store_true",
                   help="design the nominal loop only (no localization error, no delay)")
    p.add_argument("--noise", default="measured", metavar="measured|P,H",
                   help="localization error: measured from a short laser run (default) or "
                        "stated as position [m], heading [rad] sizes")
    p.add_argument("--noise-seconds", type=float, default=90.0, metavar="SECONDS",
                   help="length of the laser run the error is measured from (default 90; "
                        "over its last 30 s)")
    p.add_argument("--weight", type=float, default=1.0, metavar="W",
                   help="weight of the steady-state error against the time outside the "
                        "band (default 1)")
    p.add_argument("--pareto", type=int, default=None, metavar="K",
                   help="K >= 2 designs over the weight: settle time against steady-state "
                        "error, with a figure")
    p.add_argument("--validate", type=int, default=None, metavar="SEEDS",
                   help="run the designed and hand-picked gains in the laser loop over "
                        "seeds 0..SEEDS-1 and compare them per window")
    p.add_argument("--validate-duration", type=float, default=None, metavar="SECONDS",
                   help="length of the validation's runs (default the scenario's; later "
                        "events dropped)")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="processes (or Dask workers) of the validation (default 1)")
    p.add_argument("--executor", default="processes", choices=("processes", "dask"),
                   help="where the validation runs (default processes)")
    p.add_argument("--check", action="store_true",
                   help="exit 1 when the validation's verdict is FAIL")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=run)


def _problems(args: argparse.Namespace) -> list[str]:
    from analysis.design.noise import parse_noise
    from encircle_core.errors import ConfigError

    out = []
    if args.max_iter < 1:
        out.append(f"--max-iter must be a positive integer, not {args.max_iter}")
    for flag, val in (("--horizon", args.horizon), ("--max-turn-rate", args.max_turn_rate),
                      ("--noise-seconds", args.noise_seconds)):
        if val is not None and not (math.isfinite(val) and val > 0):
            out.append(f"{flag} must be a positive number, not {val}")
    if not (math.isfinite(args.weight) and args.weight >= 0):
        out.append(f"--weight must be a non-negative number, not {args.weight}")
    if args.pareto is not None and args.pareto < 2:
        out.append(f"--pareto must be at least 2 (a front of K designs), not {args.pareto}")
    if args.validate is not None and args.validate < 2:
        out.append(f"--validate must be at least 2 seeds (a paired interval needs 2), not "
                   f"{args.validate}")
    vd = args.validate_duration
    if vd is not None and not (math.isfinite(vd) and vd > 30):
        out.append(f"--validate-duration must exceed the 30 s steady-state window, not {vd}")
    if args.workers < 1:
        out.append(f"--workers must be at least 1, not {args.workers}")
    if args.check and args.validate is None:
        out.append("--check judges a validation: give --validate SEEDS")
    if args.nominal and args.pareto is not None:
        out.append("--pareto trades the steady-state error of the robust design; it does "
                   "not apply with --nominal")
    try:
        parse_noise(args.noise)
    except ConfigError as exc:
        out.append(str(exc))
    return out


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from analysis.design.optimize import DesignError, DesignOptions
    from encircle_core.errors import ConfigError
    from encircle_core.sim.scenario import load_scenario

    problems = _problems(args)
    try:
        scenario = load_scenario(args.scenario)
    except ConfigError as exc:
        problems += str(exc).splitlines()
        scenario = None
    if problems:
        raise ConfigError("\n".join(problems))
    assert scenario is not None
    opts = DesignOptions.quick(scenario) if args.quick else DesignOptions()
    opts = replace(opts, max_turn_rate=args.max_turn_rate, max_iter=args.max_iter,
                   objective=args.objective)
    if args.horizon is not None:
        opts = replace(opts, horizon=args.horizon)
    try:
        if args.nominal:
            content, gains = _nominal(scenario, opts, args)
        else:
            content, gains = _robust(scenario, opts, args)
    except DesignError as exc:
        print(f"encircle design: {exc}", file=sys.stderr)
        return 1
    from analysis.design.gainsfile import save_gains

    print(f"wrote {save_gains(args.out, content)}")
    if args.validate is None:
        return 0
    return _validate(scenario, gains, args)


def _progress(args: argparse.Namespace, label: str) -> Any:
    from analysis.design.robust import ProgressPrinter

    return None if args.quiet else ProgressPrinter(sys.stderr, label)


def _design(scenario: Any, opts: Any, args: Any, label: str, fn: Any) -> Any:
    """``fn(options, start, progress)`` on the quick grid first, then (without --quick) on
    ``opts`` warm-started from it."""
    from dataclasses import replace

    from analysis.design.optimize import DesignOptions

    quick = replace(DesignOptions.quick(scenario), max_turn_rate=args.max_turn_rate,
                    objective=args.objective, max_iter=args.max_iter)
    first = fn(quick if not args.quick else opts, None, _progress(args, f" {label}coarse"))
    if args.quick:
        return first
    start = (first.result if hasattr(first, "result") else first).gains
    return fn(opts, start, _progress(args, f" {label}exact"))


def _nominal(scenario: Any, opts: Any, args: Any) -> tuple[dict[str, Any], dict[str, float]]:
    from analysis.design.optimize import design_gains

    res = _design(scenario, opts, args, "", lambda o, s, p: design_gains(
        scenario, o, start=s, progress=p))
    _print_result(res)
    return res.to_json(), res.gains


def _robust(scenario: Any, opts: Any, args: Any) -> tuple[dict[str, Any], dict[str, float]]:
    from analysis.design.model import ring_order
    from analysis.design.noise import measured_noise, parse_noise, stated_noise
    from analysis.design.optimize import check_options
    from analysis.design.robust import pareto_weights, robust_design

    ring_order(scenario)  # unsupported scenario or options: refused before the laser run
    check_options(scenario, opts)
    stated = parse_noise(args.noise)
    noise = (measured_noise(scenario, args.noise_seconds) if stated is None
             else stated_noise(scenario, *stated))
    print(f"designing against: {noise.describe()}")

    def one(weight: float, label: str, start: dict[str, float] | None = None,
            refuse_worse: bool = True) -> Any:
        return _design(scenario, opts, args, label, lambda o, s, p: robust_design(
            scenario, noise, o, weight=weight, start=s or start, progress=p,
            refuse_worse=refuse_worse))

    best = one(args.weight, "")
    _print_result(best.result)
    print("predicted steady-state errors (designed / hand-picked): " + ", ".join(
        f"{q} {best.steady[q]:.3%} / {best.steady_hand_picked[q]:.3%}" for q in best.steady))
    content = {**best.to_json(), "noise": noise.to_json()}
    if args.pareto is not None:
        content["pareto"] = _pareto(scenario, one, pareto_weights(args.pareto), args)
    return content, best.result.gains


def _pareto(scenario: Any, one: Any, weights: list[float], args: Any) -> dict[str, Any]:
    from analysis.design.robust_figures import plot_pareto
    from encircle_core.io import write_json_atomic

    # continuation both ways: each weight started from its neighbour's optimum, first by
    # increasing, then by decreasing weight, keeping the lower objective (a single forward
    # pass left weight 0 at a worse local optimum than weight 30: a non-monotone front)
    designs: list[Any] = []
    for k, w in enumerate(weights):
        designs.append(one(w, f"pareto {k + 1}/{len(weights)} ",
                           designs[-1].result.gains if designs else None, False))
    for k in reversed(range(len(weights) - 1)):
        again = one(weights[k], f"pareto {k + 1}/{len(weights)} back ",
                    designs[k + 1].result.gains, False)
        if again.result.objective < designs[k].result.objective:
            designs[k] = again
    front: list[dict[str, Any]] = []
    for k, (w, d) in enumerate(zip(weights, designs, strict=True)):
        front.append({"weight": w, "gains": d.result.gains,
                      "band_objective": d.result.predicted["band_objective"],
                      "settle_time": d.result.predicted["settle_time"],
                      "steady": d.steady, "steady_index": d.steady_index})
        print(f"pareto {k + 1}/{len(weights)}: weight {w:.3g}, predicted settle time "
              f"{d.result.predicted['settle_time']}, time outside the band "
              f"{d.result.predicted['band_objective']:.4g}, steady-state index "
              f"{d.steady_index:.4g}")
    monotone = pareto_monotone(front)
    print(f"front monotone (the time outside the band rises as the steady-state index "
          f"falls): {'yes' if monotone else 'no'}")
    out = Path(args.out)
    fig = plot_pareto(front, out.with_name(f"{out.stem}-pareto.png"))
    js = write_json_atomic(out.with_name(f"{out.stem}-pareto.json"), {"front": front,
                                                                         "monotone": monotone})
    print(f"wrote {js} and {fig}")
    return {"file": js.name, "figure": fig.name, "designs": len(front), "monotone": monotone}


def pareto_monotone(front: list[dict[str, Any]], tol: float = 1e-6) -> bool:
    """True when, by increasing weight, the time outside the band never falls and the
    steady-state index never rises (beyond ``tol``, the solver's)."""
    band = [d["band_objective"] for d in front]
    index = [d["steady_index"] for d in front]
    return all(b1 >= b0 - tol and i1 <= i0 + tol for b0, b1, i0, i1 in
               zip(band, band[1:], index, index[1:], strict=False))


def _print_result(result: Any) -> None:
    s = result.solver
    g = ", ".join(f"{k}={v:.4g}" for k, v in result.gains.items())
    settle = result.predicted["settle_time"]
    print(f"IPOPT {s['return_status']} in {s['iterations']} iterations, {s['time_s']:.1f} s")
    print(f"gains: {g}")
    print(f"objective {result.objective:.4g} (scenario's gains: {result.objective_start:.4g});"
          f" predicted settle time to 2%: "
          f"{'not settled' if settle is None else f'{settle:.1f} s'}")


def _validate(scenario: Any, gains: dict[str, float], args: Any) -> int:
    from analysis.design.laser_validation import validate_in_laser_loop
    from analysis.design.robust_figures import plot_validation
    from encircle_core.io import write_json_atomic

    summary = validate_in_laser_loop(scenario, gains, list(range(args.validate)),
                                     executor=args.executor, workers=args.workers,
                                     progress=not args.quiet,
                                     duration=args.validate_duration)
    out = Path(args.out)
    js = write_json_atomic(out.with_name(f"{out.stem}-validation.json"), summary)
    fig = plot_validation(summary, out.with_name(f"{out.stem}-validation.png"))
    for line in validation_lines(summary):
        print(line)
    print(f"wrote {js} and {fig}")
    return 1 if args.check and not summary["verdict"]["pass"] else 0


def validation_lines(summary: dict[str, Any]) -> list[str]:
    """The printed table: per window and metric the paired mean difference and interval."""
    from analysis.design.laser_validation import settled_by_text

    lines = [f"laser validation of {summary['scenario']} ({summary['duration']:g} s), "
             f"seeds {summary['seeds'][0]}-{summary['seeds'][-1]} ({summary['method']}; "
             f"designed - hand-picked), "
             f"{summary['wall_s']:.0f} s wall, {summary['cpu_s']:.0f} s CPU:"]
    for w in summary["windows"]:
        parts = []
        for key, unit in (("settle_time", " s"), ("radius", ""), ("spacing", ""),
                          ("angular_speed", "")):
            c = w[key]
            parts.append(f"{key} {c['mean']:+.3g}{unit} [{c['low']:.3g}, {c['high']:.3g}]")
        by = settled_by_text(w)
        set_by = f", settle time set by {by}" if by else ""
        lines.append(f"  window {w['start']:.0f}-{w['end']:.0f} s (n={w['n']}, settled "
                     f"{w['settled']['designed']}/{w['settled']['hand-picked']}{set_by}): "
                     + "; ".join(parts))
    v = summary["verdict"]
    lines.append("verdict: PASS" if v["pass"] else "verdict: FAIL: " + "; ".join(v["reasons"]))
    return lines
