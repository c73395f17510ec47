"""``encircle verify``: the wall time of checking every claim, cold and from the cache.

Records, unit "s" (wall time of one ``encircle verify`` process, start-up included;
``ratio = baseline / value``, the speed-up):

* ``verify_cold``: every claim computed (an empty record cache), in as many worker
  processes as the machine has CPUs; baseline: the same claims in one process
  (``--workers 1 --no-cache``);
* ``verify_warm``: the same command again, every record taken from the cache (the run
  fails if one is not); baseline: ``verify_cold``.

Quick mode (the report's tests) times :data:`QUICK_CLAIMS` only, a few of the quickest
claims of :mod:`proofs`, as ``verify_cold_quick`` and ``verify_warm_quick``: the same
three runs, mostly start-up, so the cold, warm and serial paths are exercised without
computing every claim twice more. Each run has a cache folder of its own, so the user's
cache is neither read nor filled.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

NAME = "verify"
#: The claims quick mode times: proofs-only, each a fraction of a second, none in a group
#: (so the cold run spreads them over its workers).
QUICK_CLAIMS = ("lemma", "order-v1", "sec4-ties", "footnote3-laplacian", "footnote4-laplacian",
                "appendix-circulant-definitions")

_MAIN = "from analysis.cli import main; import sys; sys.exit(main({argv!r}))"


def _verify(argv: list[str], cache: Path, out: Path) -> tuple[float, list[dict[str, Any]]]:
    """Wall seconds of one ``encircle verify`` process and the records it wrote."""
    env = {**os.environ, "ENCIRCLE_CACHE": str(cache)}
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", _MAIN.format(
        argv=["verify", "--json", str(out), *argv])], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        last = (res.stderr.strip() or res.stdout.strip() or "no output").splitlines()[-1]
        raise RuntimeError(f"encircle verify exited {res.returncode}: {last}")
    return wall, json.loads(out.read_text())["claims"]


def measure(ids: Sequence[str] | None = None, suffix: str = "") -> list[dict[str, Any]]:
    """Time ``encircle verify`` (``--only ids`` when given) cold, warm and serial.

    Raises ``RuntimeError`` when a run fails or the warm run computed a record."""
    only = ["--only", *ids] if ids else []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        cold, _ = _verify(only, d / "cache", d / "cold.json")
        warm, recs = _verify(only, d / "cache", d / "warm.json")
        computed = [r["id"] for r in recs if not r.get("cached")]
        if computed:
            raise RuntimeError(f"the warm run computed {len(computed)} record(s), "
                               f"e.g. {computed[0]}")
        serial, _ = _verify([*only, "--workers", "1", "--no-cache"], d / "unused",
                            d / "serial.json")
    return [{"name": f"verify_cold{suffix}", "value": cold, "unit": "s", "baseline": serial,
             "ratio": serial / cold},
            {"name": f"verify_warm{suffix}", "value": warm, "unit": "s", "baseline": cold,
             "ratio": cold / warm}]


def run(quick: bool) -> list[dict[str, Any]]:
    """Every claim (quick: :data:`QUICK_CLAIMS`)."""
    return measure(QUICK_CLAIMS, "_quick") if quick else measure()
