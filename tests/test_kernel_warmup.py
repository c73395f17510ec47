"""`python -m encircle_core.kernel.warmup` (run by make's setup) compiles every common
kernel into numba's on-disk cache: run here in a fresh process with an empty cache folder
of its own (``NUMBA_CACHE_DIR``), which it must fill with the kernels the loops call."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from encircle_core.kernel.warmup import PATHS


def test_warm_up_compiles_the_kernels_into_an_empty_cache(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    res = subprocess.run([sys.executable, "-m", "encircle_core.kernel.warmup"], env=env,
                         capture_output=True, text=True, check=True)
    line = res.stdout.strip()
    assert line.startswith("numba kernels ready:")
    assert all(f"{name}/{mode}" in line for name, mode in PATHS)
    cached = {p.name.split(".")[0] for p in tmp_path.rglob("*.nbi")}
    # the ideal loop, the control period, the radio ring, the filter bank and the scan
    assert {"ideal_loop", "control", "ring", "localization", "compiled"} <= cached, cached
