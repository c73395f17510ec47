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
    from encircle_core.sim.builtin import builtin_description, builtin_names, builtin_text

    if args.action == "show":
        if not args.name:
            raise ConfigError("scenarios show needs a NAME")
        print(builtin_text(args.name), end="")
        return 0
    if args.name:
        raise ConfigError(f"unexpected argument {args.name!r} (did you mean 'show "
                          f"{args.name}'?)")
    for name in builtin_names():
        print(f"{name:<18} {builtin_description(name)}")
    return 0
