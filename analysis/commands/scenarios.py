"""``encircle scenarios`` and ``encircle scenarios show NAME``."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenarios", help="list the built-in scenarios, or show one as YAML")
    p.add_argument("action", nargs="?", choices=("list", "show"), default="list")
    p.add_argument("name", nargs="?", help="scenario to show")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from encircle_core.errors import ConfigError
    from encircle_core.sim.scenario import builtin_names, builtin_text, parse_scenario

    if args.action == "show":
        if not args.name:
            raise ConfigError("scenarios show needs a NAME")
        print(builtin_text(args.name), end="")
        return 0
    if args.name:
        raise ConfigError(f"unexpected argument {args.name!r} (did you mean 'show "
                          f"{args.name}'?)")
    for name in builtin_names():
        sc = parse_scenario(builtin_text(name), origin=name)
        print(f"{name:<18} {sc.description}")
    return 0
