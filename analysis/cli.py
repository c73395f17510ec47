"""The ``encircle`` command.

Each subcommand lives in :mod:`analysis.commands` as a module exposing
``register(subparsers)`` (adds its parser, sets ``func``) and is listed in
:data:`COMMANDS`. Bad input raises :class:`encircle_core.errors.ConfigError`, which
:func:`main` turns into one line per problem on stderr and exit status 2.

Threads: the commands parallelize across processes (claims, report sections, campaign
runs), so each process uses one BLAS/OpenMP thread unless ``OPENBLAS_NUM_THREADS`` /
``OMP_NUM_THREADS`` say otherwise (set before numpy loads; threaded dense solves in two
processes on two cores fight each other: measured 17 s against 2.9 s for one SDP claim).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from encircle_core.errors import ConfigError, SimulationError  # noqa: E402

COMMANDS = ("simulate", "scenarios", "plot", "verify", "certify", "bench", "report", "campaign",
            "design", "export", "localize", "mutate", "sil")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as argparse but shorter
        self.exit(2, f"{self.prog}: error: {message}\n")


class _Version(argparse.Action):
    """``encircle --version``: the package metadata's version, read only when asked."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS,
                 **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="print the installed encircle version and exit")

    def __call__(self, parser: argparse.ArgumentParser, *_: object) -> None:
        from encircle_core.version import package_version

        print(f"encircle {package_version()}")
        parser.exit(0)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="encircle", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"analysis.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"analysis.commands.{name}":
                raise
            continue
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from analysis.extras import MissingExtraError, extra_for_module, require_extras

    try:
        require_extras(args.command, args)
        return int(args.func(args) or 0)
    except MissingExtraError as exc:  # the line names the command and the extra
        print(exc, file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:  # an import an extra would bring: name the extra
        if (missing := extra_for_module(args.command, exc.name or "")) is None:
            raise
        print(missing, file=sys.stderr)
        return 2
    except ConfigError as exc:  # one line per problem
        for line in str(exc).splitlines() or ["no message"]:
            print(f"encircle {args.command}: error: {line}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"encircle {args.command}: the run stopped: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("encircle: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
