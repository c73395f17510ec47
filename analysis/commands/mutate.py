"""``encircle mutate [--quick] [--resume] [--executor processes|dask] [--workers N] --out DIR``:
mutation testing of the code the claims rest on.

Applies the operators of :mod:`analysis.mutate.operators` to the target modules
(:data:`analysis.mutate.mapping.TARGETS`), one mutant at a time in fresh processes; each
faces the claims that can reach its module and the tests that import it.
Writes each mutant's record to ``DIR/mutants/`` as it finishes (``DIR/run.json`` says
which run they belong to), then ``DIR/mutation.json`` (docs/architecture.md,
"Contracts") atomically, and prints the scores per module and the survivors. An
interrupted run continues with ``--resume``, running only the mutants without a record.
``--only GLOB`` restricts the target files and ``--per-file K`` sets how many mutants
each contributes (default 11; 1 with ``--quick``, 2 in the derivation modules of
``proofs``); ``--claims ID ...`` lets only those claims face the mutants. Bad
arguments: one line each, exit status 2, nothing written.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from encircle_core.errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mutate", help="mutation testing of the code the claims rest on")
    p.add_argument("--out", metavar="DIR", help="where to write mutation.json (required)")
    p.add_argument("--quick", action="store_true",
                   help="one mutant per target file (two in the proofs derivations) and "
                        "only the tests that import the mutated module")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted run in --out: its finished mutants are "
                        "taken from DIR/mutants, not run again")
    p.add_argument("--executor", default="processes", help="processes (default) or dask")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="mutants run at once (default: the number of CPUs)")
    p.add_argument("--only", metavar="GLOB", nargs="+",
                   help="only target files matching these globs (paths from the repository)")
    p.add_argument("--per-file", type=int, default=None, metavar="K",
                   help="mutants per target file")
    p.add_argument("--claims", metavar="ID", nargs="+",
                   help="only these claims face the mutants (default: every claim)")
    p.set_defaults(func=run)


def _validate(args: argparse.Namespace) -> list[str]:
    from analysis.campaign.executors import EXECUTORS
    from analysis.mutate import mapping

    problems = []
    if not args.out:
        problems.append("--out DIR is required")
    elif Path(args.out).exists() and not Path(args.out).is_dir():
        problems.append(f"--out {args.out!r} exists and is not a folder")
    if args.executor not in EXECUTORS:
        problems.append(f"unknown executor {args.executor!r} (choose from "
                        f"{', '.join(EXECUTORS)})")
    if args.workers is not None and args.workers < 1:
        problems.append(f"--workers must be >= 1, not {args.workers}")
    if args.per_file is not None and args.per_file < 1:
        problems.append(f"--per-file must be >= 1, not {args.per_file}")
    if args.claims:
        from analysis.commands.verify import SIM_CLAIMS
        from proofs.registry import all_claims

        unknown = sorted(set(args.claims) - {c.id for c in all_claims(SIM_CLAIMS)})
        if unknown:
            problems.append(f"--claims: unknown claim id(s) {', '.join(unknown)}")
    if args.only and not any(mapping.matches(f, args.only) for f in mapping.target_files()):
        problems.append(f"--only {' '.join(args.only)} matches no target file (targets: "
                        f"{', '.join(mapping.TARGETS)})")
    return problems


def format_scores(doc: dict) -> str:
    """Scores per module, the totals and the survivors, as printed."""
    def pct(x: float | None) -> str:
        return "-" if x is None else f"{100 * x:.1f}%"

    lines = [f"{'module':<45} {'mutants':>7} {'equiv':>5} {'verify':>7} {'all':>7}"]
    for rel, m in doc["per_module"].items():
        lines.append(f"{rel:<45} {m['mutants']:>7} {m['equivalent']:>5} "
                     f"{pct(m['score_claims']):>7} {pct(m['score_all']):>7}")
    lines.append(f"{'all':<45} {len(doc['mutants']):>7} "
                 f"{sum(m['equivalent'] for m in doc['per_module'].values()):>5} "
                 f"{pct(doc['score_claims']):>7} {pct(doc['score_all']):>7}")
    for s in doc["survivors"]:
        text = f"  survived: {s['file']}:{s['line']} {s['operator']}: {s['original']} -> " \
               f"{s['replacement']}"
        lines.append(text if len(text) <= 100 else text[:97] + "...")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from analysis.mutate.runner import Options
    from analysis.mutate.runner import run as run_mutants
    from encircle_core.io import write_json_atomic

    problems = _validate(args)
    if problems:
        raise ConfigError("\n".join(problems))
    options = Options(quick=args.quick, executor=args.executor, workers=args.workers,
                      files=tuple(args.only or ()), per_file=args.per_file,
                      claims=tuple(args.claims or ()))
    doc = run_mutants(options, progress=True, out=Path(args.out), resume=args.resume)
    path = write_json_atomic(Path(args.out) / "mutation.json", doc)
    print(format_scores(doc))
    resumed = doc["run"]["resumed"]
    print(f"wrote {path} ({len(doc['mutants'])} mutants, {doc['run']['seconds']:.0f} s, "
          f"{doc['run']['executor']} x {doc['run']['workers']}"
          + (f"; {resumed} taken from {Path(args.out) / 'mutants'}" if resumed else "") + ")")
    return 0
