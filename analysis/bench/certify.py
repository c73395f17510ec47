"""Benchmarks of ``encircle certify``: time to certify against ``n`` for each method.

Records are rates in certificates per second so that ``ratio = value / baseline`` is a
speed-up (> 1 means faster than the baseline):

* ``certify-v{V}-reduced-n{N}``: symmetry-reduced method; baseline the naive full SDP at
  the same ``n`` when it still runs (``None`` beyond, where it stalls);
* ``certify-v{V}-alln-n{N}``: all-n family (computed once per call) plus instantiation;
  baseline the reduced method at the same ``n``;
* ``certify-v{V}-full-n{N}``: the naive method alone (no baseline); sizes grow until one
  takes longer than :data:`FULL_STALL` (measured: V1 n = 40 takes about 45 s, V3 n = 40
  about 13 min).

:func:`timings` gives the raw seconds and :func:`figure` plots them.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from analysis.bench import record

NAME = "certify"
FULL_STALL = 3.0  # seconds: the next size (time grows ~30x per doubling of n) would stall


def _sizes(quick: bool) -> tuple[list[int], list[int]]:
    if quick:
        return [5, 10], [5, 10, 300]
    return [5, 10, 20, 40, 80, 120], [5, 10, 20, 40, 80, 120, 1000, 10_000, 100_000]


def timings(version: int, quick: bool) -> dict[str, dict[int, float]]:
    """Seconds to certify per method and ``n`` (one run each; SDPs are not micro-ops)."""
    from proofs.lyapunov import alln, sdp
    from proofs.lyapunov.ring import Gains

    g = Gains()
    full_ns, ns = _sizes(quick)
    out: dict[str, dict[int, float]] = {"full": {}, "reduced": {}, "all-n": {}}
    for n in full_ns:
        t0 = time.perf_counter()
        try:
            sdp.full_certificate(version, n, g)
        except (MemoryError, RuntimeError):
            break
        out["full"][n] = time.perf_counter() - t0
        if out["full"][n] > FULL_STALL:
            break
    for n in ns:
        t0 = time.perf_counter()
        sdp.reduced_certificate(version, n, g, dense=False)
        out["reduced"][n] = time.perf_counter() - t0
        t0 = time.perf_counter()
        alln.instantiate(alln.family(version, g), n, dense=False)
        out["all-n"][n] = time.perf_counter() - t0
    return out


def run(quick: bool) -> list[dict[str, Any]]:
    recs = []
    for version in ((1,) if quick else (1, 2, 3)):
        t = timings(version, quick)
        for n, s in t["full"].items():
            recs.append(record(f"certify-v{version}-full-n{n}", 1 / s, "certificates/s", None))
        for n, s in t["reduced"].items():
            base = 1 / t["full"][n] if n in t["full"] else None
            recs.append(record(f"certify-v{version}-reduced-n{n}", 1 / s, "certificates/s",
                               base))
        for n, s in t["all-n"].items():
            recs.append(record(f"certify-v{version}-alln-n{n}", 1 / s, "certificates/s",
                               1 / t["reduced"][n]))
    return recs


def figure(path: str | Path, quick: bool = False) -> dict[int, dict[str, dict[int, float]]]:
    """Plot time to certify against ``n`` (log-log), one panel per version."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from analysis.io import write_atomic

    data = {v: timings(v, quick) for v in (1, 2, 3)}
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    for ax, (v, t) in zip(axes, data.items(), strict=True):
        for method, style in (("full", "o-"), ("reduced", "s-"), ("all-n", "^-")):
            if t[method]:
                ax.loglog(list(t[method]), list(t[method].values()), style, label=method)
        ax.set_title(f"Version {v}")
        ax.set_xlabel("n (robots)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("time to certify (s)")
    axes[0].legend()
    fig.tight_layout()
    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=120))
    plt.close(fig)
    return data
