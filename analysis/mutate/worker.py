"""``python -m analysis.mutate.worker SPEC OUT``: run claims by id in this process.

``SPEC`` is a JSON file ``{"claims": [ids], "timeouts": {id: seconds}}``, optionally with
``"expected": {id: verdict}``; ``OUT`` receives ``{id: {"verdict", "status", "seconds"}}``.
Each check runs once on its asserted statement (no audit, no record cache: a mutant must be
computed), under a per-claim alarm; a check that overruns it is recorded ``status:
"timeout"``. With ``expected`` (a mutant's run: the unmutated verdicts), the worker stops
at the first claim that crashes, overruns or gives another verdict: one kill decides the
mutant, and the claims after it are left out of ``OUT``.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import Any


class ClaimTimeout(BaseException):
    """Raised by the alarm; a BaseException, so that no check's ``except`` swallows it."""


def _alarm(_signum: int, _frame: FrameType | None) -> None:
    raise ClaimTimeout


def run_spec(spec: dict[str, Any]) -> dict[str, Any]:
    """Run the claims of ``spec`` (see the module notes) and return their outcomes."""
    from analysis.commands.verify import SIM_CLAIMS
    from proofs.registry import _run_check, all_claims

    by_id = {c.id: c for c in all_claims(SIM_CLAIMS)}
    timeouts = spec.get("timeouts", {})
    expected = spec.get("expected")
    out: dict[str, Any] = {}
    signal.signal(signal.SIGALRM, _alarm)
    for cid in spec["claims"]:
        claim = by_id[cid]
        start = time.perf_counter()
        signal.setitimer(signal.ITIMER_REAL, float(timeouts.get(cid, 600.0)))
        try:
            rec = _run_check(claim, claim.asserted)
            row = {"verdict": rec["verdict"], "status": rec["status"]}
            if rec["status"] != "ok":
                row["error"] = rec["evidence"].get("error", "")
        except ClaimTimeout:
            row = {"verdict": "open", "status": "timeout"}
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        row["seconds"] = round(time.perf_counter() - start, 3)
        out[cid] = row
        if expected is not None and (row["status"] != "ok" or
                                     row["verdict"] != expected[cid]):
            break
    return out


def main(argv: list[str]) -> int:
    spec = json.loads(Path(argv[0]).read_text())
    result = run_spec(spec)
    from encircle_core.io import write_json_atomic

    write_json_atomic(argv[1], result)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
