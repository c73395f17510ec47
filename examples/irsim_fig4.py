"""paper-fig4 without its events (3 robots, 200 s) with IR-SIM as the world: our agents on
IR-SIM's diff-drive robots and lidar. Prints the Fig. 5 windows against the 2% band and
writes the run and its figure (trajectories, Fig. 5 panels) to the folder given
(default ``out/irsim-fig4``).

Run: ``python examples/irsim_fig4.py [OUT] [--duration S] [--seed N]`` (needs the
``peers`` and ``plot`` extras).
"""

from __future__ import annotations

import argparse
import sys

import encircle_core as ec


def main(argv: list[str] | None = None) -> int:
    """Run, print the verdict's lines, save; exit 0 on PASS, 1 on FAIL, 2 on bad input."""
    from analysis import plot_run
    from analysis.peers.irsim import run_irsim, without_events

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="out/irsim-fig4")
    ap.add_argument("--duration", type=float, default=200.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        run = run_irsim(without_events(ec.load_scenario("paper-fig4")),
                        duration=args.duration, seed=args.seed)
    except ec.ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for w in run.verdict["windows"]:
        parts = ", ".join(f"{q} {v['max_rel_err']:.2%} (tolerance {v['tolerance']:.0%})"
                          for q, v in w["quantities"].items())
        print(f"{'PASS' if w['pass'] else 'FAIL'} window {w['start']:g}-{w['end']:g} s, "
              f"n={w['n']}: {parts}")
    if not run.verdict["windows"]:
        print(f"FAIL no steady-state window in {args.duration:g} s")
    for warning in run.verdict["warnings"]:
        print(f"warning: {warning}")
    run.save(args.out)
    print(plot_run(run, args.out))
    return 0 if run.verdict["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
