"""`python -m encircle_core.kernel.warmup` runs every common compiled path and leaves the
kernels in numba's on-disk cache."""

from __future__ import annotations

from pathlib import Path

import encircle_core.kernel as kernel
from encircle_core.kernel.warmup import PATHS, warm_up


def test_warm_up_runs_each_path_and_fills_the_cache() -> None:
    took = warm_up(0.2)
    assert list(took) == [f"{name}/{mode}" for name, mode in PATHS]
    assert all(t >= 0 for t in took.values())
    cache = Path(kernel.__file__).parent / "__pycache__"
    stems = {p.name.split(".")[0] for p in cache.glob("*.nbi")}
    assert {"ideal_loop", "localization", "control", "ring"} <= stems, stems
