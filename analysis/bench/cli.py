"""Start-up time of the ``encircle`` command (it imports heavy modules lazily).

Records, unit "s" (wall time of one process, best of a few; ``ratio = baseline / value``,
the speed-up):

* ``cli_help_startup``: ``encircle --help``;
* ``cli_scenarios_startup``: ``encircle scenarios`` (reads and validates every built-in);

The baseline is the same command in a process that first imports, eagerly, what the commands
need when they run (the simulator, the plots, the proofs registry): what the start-up would
cost without lazy imports.
"""

from __future__ import annotations

import subprocess
import sys
import time
from typing import Any

NAME = "cli"

_EAGER = ("import encircle_core.sim.simulate, analysis.plots, proofs.registry; "
          "from analysis.cli import main; import sys; sys.exit(main({argv!r}))")
_LAZY = "from analysis.cli import main; import sys; sys.exit(main({argv!r}))"


def _wall(code: str, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


def run(quick: bool) -> list[dict[str, Any]]:
    """Time the two start-ups against their eager baselines."""
    repeat = 2 if quick else 5
    out = []
    for name, argv in (("cli_help_startup", ["--help"]),
                       ("cli_scenarios_startup", ["scenarios"])):
        value = _wall(_LAZY.format(argv=argv), repeat)
        base = _wall(_EAGER.format(argv=argv), repeat)
        out.append({"name": name, "value": value, "unit": "s", "baseline": base,
                    "ratio": base / value})
    return out
