"""Benchmarks: each module here exports ``NAME`` and ``run(quick: bool) -> list[dict]``.

Every record is ``{"name", "value", "unit", "baseline", "ratio"}`` where ``baseline`` is
a simpler implementation of the same work timed in the same process and
``ratio = value / baseline`` for throughputs (the speed-up). See docs/architecture.md, "Contracts".
"""

from __future__ import annotations

import importlib
import pkgutil
import time
from collections.abc import Callable
from types import ModuleType
from typing import Any


def available() -> dict[str, ModuleType]:
    """Benchmark modules by ``NAME``."""
    out: dict[str, ModuleType] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        out[module.NAME] = module
    return out


def best_time(fn: Callable[[], Any], *, repeat: int = 5, min_time: float = 0.05) -> float:
    """Best wall-clock seconds per call of ``fn`` over ``repeat`` batches.

    Each batch calls ``fn`` enough times to last at least ``min_time`` seconds.
    """
    fn()
    number = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        elapsed = time.perf_counter() - t0
        if elapsed >= min_time or number >= 1 << 20:
            break
        number *= 2
    best = elapsed / number
    for _ in range(repeat - 1):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def record(name: str, value: float, unit: str, baseline: float | None) -> dict[str, Any]:
    """One benchmark record; ``ratio`` is ``value / baseline`` (a speed-up for rates)."""
    ratio = None if not baseline else value / baseline
    return {"name": name, "value": value, "unit": unit, "baseline": baseline, "ratio": ratio}
