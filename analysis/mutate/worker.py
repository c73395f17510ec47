"""``python -m analysis.mutate.worker SPEC OUT``: run claims by id in this process.

``SPEC`` is a JSON file ``{"claims": [ids], "timeout": seconds, "trace": bool}``; ``OUT``
receives ``{id: {"verdict", "status", "seconds"[, "files"]}}``. Each check runs once on its
asserted statement (no audit, no record cache: a mutant must be computed), under a
per-claim alarm; a check that overruns it is recorded ``status: "timeout"``. With
``trace``, the caches of every loaded module of the repository are cleared before each
claim and the repository files whose code the check calls are recorded (``files``,
relative paths): that is the module -> claims map of :mod:`analysis.mutate.mapping`.
"""

from __future__ import annotations

import functools
import json
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("encircle_core", "proofs", "analysis")


class ClaimTimeout(BaseException):
    """Raised by the alarm; a BaseException, so that no check's ``except`` swallows it."""


def _alarm(_signum: int, _frame: FrameType | None) -> None:
    raise ClaimTimeout


def clear_repository_caches() -> None:
    """Clear every ``functools`` cache defined in a loaded module of the repository."""
    for name, module in list(sys.modules.items()):
        if module is None or name.split(".")[0] not in PACKAGES:
            continue
        for obj in list(vars(module).values()):
            if isinstance(obj, functools._lru_cache_wrapper) and \
                    getattr(obj, "__module__", None) == name:
                obj.cache_clear()


def _traced(fn: Any, files: set[str]) -> Any:
    prefix = str(ROOT) + "/"
    seen_codes: set[Any] = set()

    def on_call(frame: FrameType, event: str, _arg: Any) -> None:
        code = frame.f_code
        if code not in seen_codes:
            seen_codes.add(code)
            path = code.co_filename
            if path.startswith(prefix):
                files.add(path[len(prefix):])
        return None

    sys.settrace(on_call)
    try:
        return fn()
    finally:
        sys.settrace(None)


def run_spec(spec: dict[str, Any]) -> dict[str, Any]:
    """Run the claims of ``spec`` (see the module notes) and return their outcomes."""
    from analysis.commands.verify import SIM_CLAIMS
    from proofs.registry import _run_check, all_claims

    by_id = {c.id: c for c in all_claims(SIM_CLAIMS)}
    timeout = float(spec.get("timeout", 120.0))
    out: dict[str, Any] = {}
    signal.signal(signal.SIGALRM, _alarm)
    for cid in spec["claims"]:
        claim = by_id[cid]
        files: set[str] = set()
        if spec.get("trace"):
            clear_repository_caches()
        start = time.perf_counter()
        signal.setitimer(signal.ITIMER_REAL, timeout)
        try:
            if spec.get("trace"):
                rec = _traced(lambda c=claim: _run_check(c, c.asserted), files)
            else:
                rec = _run_check(claim, claim.asserted)
            row = {"verdict": rec["verdict"], "status": rec["status"]}
            if rec["status"] != "ok":
                row["error"] = rec["evidence"].get("error", "")
        except ClaimTimeout:
            row = {"verdict": "open", "status": "timeout"}
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        row["seconds"] = round(time.perf_counter() - start, 3)
        if spec.get("trace"):
            row["files"] = sorted(files)
        out[cid] = row
    return out


def main(argv: list[str]) -> int:
    spec = json.loads(Path(argv[0]).read_text())
    result = run_spec(spec)
    from encircle_core.io import write_json_atomic

    write_json_atomic(argv[1], result)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
