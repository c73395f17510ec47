"""The campaign figure: success rate per level (or swept value) and the distribution of
recovery times of the successful runs."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from encircle_core.io import write_atomic  # noqa: E402


def plot_campaign(rows: Sequence[dict[str, Any]], summary: dict[str, Any], path: Path) -> Path:
    """Write the two-panel PNG to ``path`` (atomically) and return it."""
    groups = summary["levels"]
    swept = summary.get("sweep_key")
    labels = [f"{g['sweep_value']:g}" if swept else f"{g['level']:g}" for g in groups]
    xlabel = swept if swept else f"{summary['fault']['magnitude']} [{summary['fault']['unit']}]"
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.5))
    ax1.plot(range(len(groups)), [g["success_rate"] for g in groups], "o-")
    ax1.set_xticks(range(len(groups)), labels)
    ax1.set_ylim(-0.05, 1.05)
    ax1.set_xlabel(xlabel)
    ax1.set_ylabel("success rate")
    ax1.set_title(f"{summary['fault']['name']}: {groups[0]['runs']} seeds per point")
    data = []
    for g in groups:
        key = "sweep_value" if swept else "level"
        data.append([r["recovery_time"] for r in rows
                     if r[key] == g[key] and r["success"]] or [float("nan")])
    ax2.boxplot(data, positions=range(len(groups)))
    ax2.set_xticks(range(len(groups)), labels)
    ax2.set_xlabel(xlabel)
    ax2.set_ylabel("recovery time [s]")
    fig.tight_layout()
    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)
    return path
