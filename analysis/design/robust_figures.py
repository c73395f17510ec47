"""Figures of the robust design: the Pareto front (predicted settle time against the
predicted steady-state error) and the laser-loop validation (paired differences per
window with their 95% intervals). Both written atomically; each returns the path."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from analysis.design.figures import _save, plt

__all__ = ["plot_pareto", "plot_validation"]

_METRICS = (("settle_time", "settle time [s]"), ("radius", "radius error"),
            ("spacing", "spacing error"), ("angular_speed", "angular-speed error"))


def plot_pareto(front: list[dict[str, Any]], path: str | Path) -> Path:
    """The designs of ``--pareto K`` (``band_objective``, ``steady_index``, ``weight``,
    ``settle_time`` each), the steady-state index against the transient's objective."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    x = [d["band_objective"] for d in front]
    y = [d["steady_index"] for d in front]
    ax.plot(x, y, "o-", color="C0")
    for d in front:
        settle = d["settle_time"]
        ax.annotate(f"w={d['weight']:.3g}, {'-' if settle is None else f'{settle:.1f} s'}",
                    (d["band_objective"], d["steady_index"]), fontsize=7,
                    xytext=(4, 4), textcoords="offset points")
    ax.axhline(1.0, color="0.4", ls="--", lw=0.8, label="hand-picked gains (steady state)")
    ax.set_xlabel("fraction of the horizon outside the 2% band (predicted, nominal loop)")
    ax.set_ylabel("steady-state error / hand-picked's (predicted)")
    ax.set_title("Pareto front of the robust design (weight w, predicted settle time)",
                 fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_validation(summary: dict[str, Any], path: str | Path) -> Path:
    """Per window, the mean paired difference (designed - hand-picked) of each metric with
    its 95% interval; 0 dashed (below 0: the designed gains do better)."""
    windows = summary["windows"]
    fig, axes = plt.subplots(1, len(_METRICS), figsize=(11.0, 3.2))
    labels = [f"{w['start']:.0f}-{w['end']:.0f}" for w in windows]
    for ax, (key, title) in zip(axes, _METRICS, strict=True):
        for j, w in enumerate(windows):
            c = w[key]
            ax.errorbar([j], [c["mean"]], yerr=[[c["mean"] - c["low"]], [c["high"] - c["mean"]]],
                        fmt="o", color="C0" if c["low"] <= 0 else "C3", capsize=3)
        ax.axhline(0.0, color="0.3", ls="--", lw=0.8)
        ax.set_xticks(range(len(windows)), labels, fontsize=7, rotation=30)
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("designed - hand-picked")
    v = "PASS" if summary["verdict"]["pass"] else "FAIL"
    fig.suptitle(f"{summary['scenario']}: paired differences over seeds "
                 f"{summary['seeds'][0]}-{summary['seeds'][-1]}, 95% paired-t intervals "
                 f"(window, s); {v}", fontsize=9)
    return _save(fig, path)
