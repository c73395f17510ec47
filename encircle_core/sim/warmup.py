"""Compile the simulator's numba kernels ahead of their first use.

``python -m encircle_core.sim.warmup`` runs one short simulation per code path that
calls a compiled kernel (ideal localization, whose stretches between events run as one
compiled block of control periods; the laser loop, period by period, with a cooperating and
with a silent target, which use the filter bank, the registration, the ray caster and the
detector) so that numba compiles them and stores them in its on-disk cache
(``__pycache__`` beside the sources, :mod:`encircle_core.kernel.cache`). Later processes
load them from there instead of compiling: on a fresh clone the first ``encircle verify``
otherwise spends about 30 s of CPU per worker compiling. ``make`` runs it after installing.
Kernels of rarer paths (e.g. the cell lists of very large teams) still compile on first use.
"""

from __future__ import annotations

import sys
import time

__all__ = ["warm_up"]

#: (built-in scenario, localization) pairs whose runs reach every common kernel
PATHS = (("paper-fig4", "ideal"), ("paper-fig4", "laser"), ("noncooperating", "laser"))


def warm_up(duration: float = 1.0) -> dict[str, float]:
    """Run each of :data:`PATHS` for ``duration`` s; returns the seconds each took (the
    compile time when the cache was cold, a few milliseconds when it was warm)."""
    from encircle_core.sim.scenario import load_scenario
    from encircle_core.sim.simulate import simulate

    out: dict[str, float] = {}
    for name, mode in PATHS:
        t0 = time.perf_counter()
        simulate(load_scenario(name), localization=mode, duration=duration, seed=0)
        out[f"{name}/{mode}"] = time.perf_counter() - t0
    return out


def main() -> int:
    took = warm_up()
    print("numba kernels ready: " + ", ".join(f"{k} {v:.1f} s" for k, v in took.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
