"""``encircle verify [--json PATH] [--only ID ...] [--mutants] [--workers N] [--no-cache]``:
run every claim check of ``proofs``.

Prints one row per claim (id, verdict, method, one line of evidence) in at most 100 columns and
writes the claims file (docs/architecture.md, "Contracts"): every record carries ``scope`` and
``depends_on``; with ``--mutants`` also ``mutants`` (``{"change", "verdict", "killed"}``) and
the file a top-level ``mutation`` record (``{"mutants", "killed"}``) plus the dependency
``edges``. The claims that need the simulator (:mod:`analysis.claims_sim`) are added to the
registry's by name, so that ``proofs`` stays independent of ``encircle_core``. Claims run
in worker processes (``--workers``, default: the CPU count), the
records in registry order whatever the scheduling. A record computed by the very same code
and library versions is reused from the on-disk cache (:mod:`proofs.record_cache`; the last
line says how many; ``--no-cache`` computes all). Exit 0 when every check ran, 1 when one
crashed.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from analysis.io import write_json_atomic
from encircle_core.errors import ConfigError
from proofs.record_cache import jsonable

WIDTH = 100
#: claims that need the simulator (see those modules)
SIM_CLAIMS = ("analysis.claims_sim", "analysis.claims_identification",
              "analysis.claims_closed_loop", "analysis.claims_locality",
              "analysis.claims_versions", "analysis.claims_code")
_COLS = (28, 11, 16)  # id, verdict, method; the rest is evidence


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("verify", help="machine-check every claim of the paper")
    p.add_argument("--json", metavar="PATH", default="reports/claims.json",
                   help="where to write the claims file (default: reports/claims.json)")
    p.add_argument("--only", metavar="ID", nargs="+", help="run only these claim ids")
    p.add_argument("--mutants", action="store_true",
                   help="also run every claim's mutants (changed statements whose verdict "
                        "must differ) and report the mutation score")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (default: the number of CPUs; 1 = in-process)")
    p.add_argument("--no-cache", action="store_true",
                   help="compute every record (by default a record computed by the very same "
                        "code and library versions is reused from $ENCIRCLE_CACHE, else "
                        "~/.cache/encircle)")
    p.set_defaults(func=run)


def _one_line(rec: dict[str, Any]) -> str:
    if rec.get("status") == "crashed":
        return "CRASHED: " + str(rec["evidence"].get("error", ""))
    if rec.get("condition"):
        return "holds iff " + rec["condition"]
    cx = rec.get("counterexample")
    if cx:
        return "counterexample: " + json.dumps(cx, separators=(",", ":"))
    ev = rec.get("evidence", {})
    for key, val in ev.items():
        if isinstance(val, str | int | float):
            return f"{key}: {val}"
    return json.dumps(ev, separators=(",", ":"), default=str)


def _clip(text: str, width: int) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= width else text[: width - 3] + "..."


def format_table(records: list[dict[str, Any]]) -> str:
    """The verification table; every line is at most :data:`WIDTH` characters."""
    w_id, w_v, w_m = _COLS
    w_e = WIDTH - (w_id + w_v + w_m + 3)
    lines = [f"{'id':<{w_id}} {'verdict':<{w_v}} {'method':<{w_m}} evidence",
             "-" * WIDTH]
    for r in records:
        method = ",".join(r.get("methods", [])) or "-"
        verdict = r["verdict"] if r.get("status") != "crashed" else "CRASHED"
        lines.append(f"{_clip(r['id'], w_id):<{w_id}} {verdict:<{w_v}} "
                     f"{_clip(method, w_m):<{w_m}} {_clip(_one_line(r), w_e)}")
    counts: dict[str, int] = {}
    for r in records:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    lines.append("-" * WIDTH)
    lines.append(_clip(f"{len(records)} claims: " + ", ".join(f"{k} {v}" for k, v in
                                                               sorted(counts.items())), WIDTH))
    return "\n".join(lines)


def claims_document(records: list[dict[str, Any]]) -> dict[str, Any]:
    """``{"claims": [...], "edges": [[id, dependency], ...]}`` and, when the records ran
    their mutants, ``"mutation": {"mutants": N, "killed": K}``."""
    from proofs.registry import mutation_score

    doc: dict[str, Any] = {"claims": jsonable(records),
                           "edges": [[r["id"], d] for r in records
                                     for d in r.get("depends_on", [])]}
    if any("mutants" in r for r in records):
        doc["mutation"] = mutation_score(records)
    return doc


def write_claims(path: str | Path, records: list[dict[str, Any]]) -> Path:
    """Write the claims file (docs/architecture.md, "Contracts"; :func:`claims_document`)
    atomically.

    Parameters
    ----------
    path
        Where to write it.
    records
        Claim records as :func:`proofs.registry.run_claims` returns them; they pass
        through :func:`jsonable` first.

    Returns
    -------
    The path written.
    """
    return write_json_atomic(path, claims_document(records))


def run(args: argparse.Namespace) -> int:
    import os
    import time

    from proofs.record_cache import RecordCache
    from proofs.registry import mutation_score, run_claims

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, not {args.workers}")
    workers = args.workers or os.cpu_count() or 1
    start = time.perf_counter()
    cache = None if args.no_cache else RecordCache()
    try:
        records = run_claims(args.only, mutants=args.mutants, workers=workers,
                             extra=SIM_CLAIMS, cache=cache)
    except KeyError as exc:
        raise ConfigError(str(exc.args[0])) from None
    print(format_table(records))
    if args.mutants:
        score = mutation_score(records)
        survivors = [f"{r['id']}: {m['change']}" for r in records for m in r["mutants"]
                     if not m["killed"]]
        print(_clip(f"mutation: {score['killed']}/{score['mutants']} mutants killed "
                    f"({score['mutants'] / max(len(records), 1):.2f} per claim)", WIDTH))
        for s in survivors:
            print(_clip(f"  survived: {s}", WIDTH))
    write_claims(args.json, records)
    print(f"wrote {args.json} ({time.perf_counter() - start:.1f} s, {workers} worker(s))")
    if cache is not None:
        print(f"cache: {cache.hits} of {len(records)} records reused (same code and "
              "libraries; --no-cache computes all)")
    crashed = [r["id"] for r in records if r.get("status") == "crashed"]
    if crashed:
        print(f"crashed: {', '.join(crashed)}", file=sys.stderr)
        return 1
    return 0
