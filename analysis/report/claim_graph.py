"""The dependency graph of the claims (``depends_on``): which verdict rests on which, drawn
in layers (a claim one layer right of the deepest claim it rests on), coloured by verdict.
Claims that neither rest on another nor support one are counted, not drawn."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from encircle_core.io import write_atomic  # noqa: E402

COLOURS = {"proved": "#1a9850", "confirmed": "#91cf60", "conditional": "#fdae61",
           "refuted": "#d73027", "open": "#bbbbbb"}


def layers(records: list[dict[str, Any]]) -> dict[str, int]:
    """Layer of every claim that takes part in an edge: 0 for one resting on nothing,
    else one more than the deepest claim it rests on (the graph is acyclic: the registry
    refuses cycles)."""
    deps = {r["id"]: [d for d in r.get("depends_on", [])] for r in records}
    used = {d for ds in deps.values() for d in ds} | {i for i, ds in deps.items() if ds}
    depth: dict[str, int] = {}

    def of(i: str) -> int:
        if i not in depth:
            depth[i] = 1 + max((of(d) for d in deps.get(i, [])), default=-1)
        return depth[i]

    return {i: of(i) for i in sorted(used)}


def plot_dependencies(records: list[dict[str, Any]], path: Path) -> tuple[Path, int]:
    """Draw the graph into ``path``; returns the path and how many claims stand alone."""
    depth = layers(records)
    verdict = {r["id"]: r["verdict"] for r in records}
    cols: dict[int, list[str]] = {}
    for i, d in sorted(depth.items(), key=lambda kv: (kv[1], kv[0])):
        cols.setdefault(d, []).append(i)
    tall = max((len(v) for v in cols.values()), default=1)
    fig, ax = plt.subplots(figsize=(3.2 * max(len(cols), 1) + 1, 0.42 * tall + 1.2))
    pos = {i: (d, -k) for d, ids in cols.items() for k, i in enumerate(ids)}
    for r in records:
        for d in r.get("depends_on", []):
            (x0, y0), (x1, y1) = pos[d], pos[r["id"]]
            ax.annotate("", xy=(x1 - 0.3, y1), xytext=(x0 + 0.3, y0),
                        arrowprops={"arrowstyle": "->", "color": "0.5", "lw": 0.7})
    for i, (x, y) in pos.items():
        ax.text(x, y, i, ha="center", va="center", fontsize=7,
                bbox={"boxstyle": "round,pad=0.25", "fc": COLOURS.get(verdict[i], "white"),
                      "ec": "0.3", "lw": 0.5})
    for v, c in COLOURS.items():
        ax.plot([], [], "s", color=c, label=v)
    ax.legend(loc="lower right", fontsize=7, frameon=False)
    ax.set_xlim(-0.6, max(cols, default=0) + 0.6)
    ax.set_ylim(-tall, 1)
    ax.axis("off")
    ax.set_title("what each verdict rests on (arrow: from the claim relied on)", fontsize=9)
    fig.tight_layout()

    def write(fh: Any) -> None:
        fig.savefig(fh, format="png", dpi=110)

    write_atomic(path, write)
    plt.close(fig)
    return path, len(records) - len(depth)
