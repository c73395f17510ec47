"""`python -m encircle_core.sim.warmup` (run by make's setup) compiles every common
kernel into numba's on-disk cache: run here in a fresh process with an empty cache folder
of its own (``NUMBA_CACHE_DIR``), which it must fill with the kernels the loops call; a
second fresh process on that cache then runs the same paths without compiling anything.

The first process compiles every kernel (about 35 s of CPU), so the test is slow."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from encircle_core.sim.warmup import PATHS

pytestmark = pytest.mark.slow

# In a fresh process: the warm-up's paths again, then every compiled function's
# compilations, as numba counts them (a miss is a compilation, a hit a load from the cache).
_COUNT = """
import json, sys
from numba.core.registry import CPUDispatcher
from encircle_core.sim.warmup import warm_up
warm_up()
hits = misses = 0
for name, mod in list(sys.modules.items()):
    if not name.startswith("encircle_core."):
        continue
    for obj in vars(mod).values():
        if isinstance(obj, CPUDispatcher) and obj.__module__ == name:
            hits += sum(obj.stats.cache_hits.values())
            misses += sum(obj.stats.cache_misses.values())
print(json.dumps({"hits": hits, "misses": misses}))
"""


def test_warm_up_fills_an_empty_cache_and_a_fresh_process_then_compiles_nothing(
        tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    res = subprocess.run([sys.executable, "-m", "encircle_core.sim.warmup"], env=env,
                         capture_output=True, text=True, check=True)
    line = res.stdout.strip()
    assert line.startswith("numba kernels ready:")
    assert all(f"{name}/{mode}" in line for name, mode in PATHS)
    cached = {p.name.split(".")[0] for p in tmp_path.rglob("*.nbi")}
    # the block of periods, the control period, the radio ring, the filter bank, the scan,
    # and the laser loop's odometry and dominance check
    assert {"period", "control", "ring", "localization", "compiled", "onboard"} <= cached, \
        cached
    again = subprocess.run([sys.executable, "-c", _COUNT], env=env, capture_output=True,
                           text=True, check=True)
    counts = json.loads(again.stdout.strip().splitlines()[-1])
    assert counts["misses"] == 0 and counts["hits"] >= len(cached), counts
