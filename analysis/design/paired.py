"""Paired comparison of two gain sets over the same seeds: the mean difference and its 95%
interval by the paired t statistic, and the acceptance verdict computed from the intervals
(docs/architecture.md, "Robust gain design")."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["CONFIDENCE", "paired_interval", "verdict"]

#: Two-sided confidence of the intervals.
CONFIDENCE = 0.95


def paired_interval(designed: Sequence[float], hand_picked: Sequence[float],
                    confidence: float = CONFIDENCE) -> dict[str, Any]:
    """Mean of ``designed - hand_picked`` (paired by seed) with its paired-t interval.

    ``mean +- t_{(1 + c)/2, n - 1} sd / sqrt(n)``, ``sd`` the sample standard deviation of
    the differences (``ddof = 1``). With fewer than 2 pairs the interval is infinite.
    """
    from scipy.stats import t as student_t

    a, b = np.asarray(designed, dtype=float), np.asarray(hand_picked, dtype=float)
    if a.shape != b.shape:
        raise ValueError("paired samples must have the same length")
    d = a - b
    n = len(d)
    mean = float(np.mean(d)) if n else math.nan
    if n < 2:
        return {"n": n, "mean": mean, "sd": math.nan, "low": -math.inf, "high": math.inf,
                "differences": d.tolist()}
    sd = float(np.std(d, ddof=1))
    half = float(student_t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return {"n": n, "mean": mean, "sd": sd, "low": mean - half, "high": mean + half,
            "designed_mean": float(np.mean(a)), "hand_picked_mean": float(np.mean(b)),
            "differences": d.tolist()}


def verdict(windows: list[dict[str, Any]]) -> dict[str, Any]:
    """PASS when the designed gains settle sooner in the first window (the interval of the
    settle-time difference below 0) and are no worse on every steady-state error of every
    window (the interval's low end at or below 0: not significantly worse)."""
    reasons = []
    for j, w in enumerate(windows):
        s = w["settle_time"]
        if j == 0 and not s["high"] < 0:
            reasons.append(f"window {j} ({w['start']:g}-{w['end']:g} s): settle time not "
                           f"sooner (difference {s['mean']:+.3g} s, 95% interval "
                           f"[{s['low']:.3g}, {s['high']:.3g}])")
        for q in ("radius", "spacing", "angular_speed"):
            c = w[q]
            if not c["low"] <= 0:
                reasons.append(f"window {j} ({w['start']:g}-{w['end']:g} s): {q} error worse "
                               f"(difference {c['mean']:+.3g}, 95% interval "
                               f"[{c['low']:.3g}, {c['high']:.3g}])")
    return {"pass": not reasons, "reasons": reasons}
