"""``encircle verify [--json PATH] [--only ID ...]``: run every claim check of ``proofs``.

Prints one row per claim (id, verdict, method, one line of evidence) in at most 100 columns and
writes the claims file (DESIGN.md section 5). Exit 0 when every check ran, 1 when one crashed.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from analysis.io import write_json_atomic
from encircle_core.errors import ConfigError

WIDTH = 100
_COLS = (28, 11, 16)  # id, verdict, method; the rest is evidence


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("verify", help="machine-check every claim of the paper")
    p.add_argument("--json", metavar="PATH", default="reports/claims.json",
                   help="where to write the claims file (default: reports/claims.json)")
    p.add_argument("--only", metavar="ID", nargs="+", help="run only these claim ids")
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


def jsonable(obj: Any) -> Any:
    """Plain JSON values: numpy scalars/arrays unwrapped, non-finite floats and other objects
    (sympy expressions) as strings, so the claims file is always valid JSON."""
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, bool) or obj is None or isinstance(obj, str | int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else str(obj)
    return str(obj)


def write_claims(path: str | Path, records: list[dict[str, Any]]) -> Path:
    """Write the claims file ``{"claims": [...]}`` (DESIGN.md section 5) atomically.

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
    return write_json_atomic(path, {"claims": jsonable(records)})


def run(args: argparse.Namespace) -> int:
    from proofs.registry import run_claims

    try:
        records = run_claims(args.only)
    except KeyError as exc:
        raise ConfigError(str(exc.args[0])) from None
    print(format_table(records))
    write_claims(args.json, records)
    print(f"wrote {args.json}")
    crashed = [r["id"] for r in records if r.get("status") == "crashed"]
    if crashed:
        print(f"crashed: {', '.join(crashed)}", file=sys.stderr)
        return 1
    return 0
