"""Section 3: the laser and the marker detector, with the numbers their figures plot (one
scan with its detections; probability of detection against range and viewing angle; NEES
of the reported covariances)."""

from __future__ import annotations

from typing import Any

import numpy as np

from analysis.report.base import Context, SectionResult, fmt, image, table

TITLE = "3. Sensing: laser scans and marker detection"
TRIALS = {False: 6000, True: 600}  # single-marker trials: full, --quick


def _bins(edges: np.ndarray, pd: np.ndarray, counts: np.ndarray, unit: str
          ) -> list[tuple[Any, ...]]:
    return [(f"{edges[k]:.2g}-{edges[k + 1]:.2g} {unit}",
             float(pd[k]) if counts[k] else None, int(counts[k])) for k in range(len(pd))]


def pd_table(stats: dict[str, Any]) -> str:
    """Pd by range and Pd by viewing angle, side by side (empty cells pad the shorter)."""
    by_range = _bins(stats["range_edges"], stats["pd_range"], stats["n_range"], "m")
    by_angle = _bins(stats["angle_edges_deg"], stats["pd_angle"], stats["n_angle"], "deg")
    rows = []
    for k in range(max(len(by_range), len(by_angle))):
        left = by_range[k] if k < len(by_range) else ("", "", "")
        right = by_angle[k] if k < len(by_angle) else ("", "", "")
        rows.append((*left, *right))
    return table(("range", "Pd", "trials", "viewing angle", "Pd", "trials"), rows)


def _nees_rows(stats: dict[str, Any]) -> list[tuple[Any, ...]]:
    rows = []
    for key, label in (("nees_all", "all viewing angles"), ("nees_80", "viewing angle <= 80 deg")):
        r = stats[key]
        rows.append((label, r["mean"], f"[{fmt(r['lower'])}, {fmt(r['upper'])}]", r["n"],
                     "passed" if r["passed"] else "**failed**"))
    return rows


def build(ctx: Context) -> SectionResult:
    """Plot one scan and the detection statistics; quote their numbers.

    Parameters
    ----------
    ctx
        The report being built; ``--quick`` uses 600 single-marker trials instead of 6000.

    Returns
    -------
    Markdown with both figures and tables of Pd by range, Pd by viewing angle and NEES.
    """
    from analysis.figures.scan import detection_statistics_figure, plot_scan

    n = TRIALS[ctx.quick]
    scan_png = ctx.figure("scan.png")
    scan = plot_scan(scan_png, rng=ctx.rng("scan"))
    stats_png = ctx.figure("detection-statistics.png")
    stats = detection_statistics_figure(stats_png, ctx.rng("detection-statistics"), n=n)
    md = [f"## {TITLE}",
          "The paper's sensor is a Hokuyo URG-04LX limited to 2 m (Sec. 6) and each robot "
          "carries a cardboard marker that others detect as an indentation in their scans; "
          "the paper gives no detection figures, so these numbers are ours only.",
          image(ctx, scan_png, "One scan of robot R0 (five robots on the circle, the target, "
                "posts and walls), with its anonymous detections and their covariances"),
          f"In this scan robot R0 reports **{scan['n_detections']} detections**; "
          f"**{scan['n_markers_in_view']} markers** (other robots and the target) lie inside "
          "its perception set D_p.",
          image(ctx, stats_png, f"Detection statistics over {n} single-marker trials"),
          f"Over {n} single-marker trials (range 0.1-2.2 m, viewing angle 0-90 deg, any "
          f"bearing in the field of view): false positives **{stats['false_positives']}**, "
          f"error std along the beam **{stats['along_std'] * 100:.2f} cm**, across it "
          f"**{stats['across_std'] * 100:.2f} cm**.",
          "Normalised estimation error squared of the detections (chi-square with 2 dof: "
          "mean 2 if the covariances are right; 95% bounds for the sample mean):",
          table(("detections", "NEES mean", "95% bounds", "detections used", "test"),
                _nees_rows(stats)),
          "Probability of detection (Pd) against range (viewing angle uniform 0-90 deg) and "
          "against viewing angle (0 = face-on; range 0.1-1.8 m):",
          pd_table(stats)]
    return SectionResult("\n\n".join(md), figures=[ctx.rel(scan_png), ctx.rel(stats_png)])
