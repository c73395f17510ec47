"""Report section: fault campaigns (:mod:`analysis.campaign`). Per fault, the success rate
with its Wilson 95% interval and the recovery-time quantiles at its default magnitude,
every failed seed with the one command that re-runs it; the target-speed
breakdown curve (success rate against the ratio of target to robot speed); and the faults
this simulator cannot run yet, each with its one-line reason.

Sizes (:data:`SIZES`): ``--quick`` (the tests) 1 seed of 2 faults, ideal localization,
60 s runs; the default (``make report``) 2 seeds per fault in the laser loop and a 5-level
breakdown curve of 2 seeds in the ideal loop, 150 s runs, on local processes; full mode
(``encircle report --full``) 100 seeds per fault in the laser loop and a
9-level curve of 20 seeds, on a Dask LocalCluster.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis.report.base import Context, SectionResult, fmt, image, table  # noqa: E402

TITLE = "Robustness: fault campaigns"


@dataclass(frozen=True)
class Size:
    """How big the campaigns of one report mode are."""

    faults: tuple[str, ...] | None  # None: every fault the simulator supports
    seeds: int
    localization: str
    duration: float
    curve_levels: tuple[float, ...]
    curve_seeds: int
    curve_localization: str
    executor: str


SIZES = {
    "quick": Size(("kidnap", "short-radio"), 1, "ideal", 60.0, (0.1, 1.5), 1, "ideal",
                  "processes"),
    "default": Size(None, 2, "laser", 150.0, (0.05, 0.1, 0.2, 0.5, 1.0), 2, "ideal",
                    "processes"),
    "full": Size(None, 100, "laser", 200.0, (0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5),
                 20, "laser", "dask"),
}


def mode(ctx: Context) -> str:
    """``quick``, ``full`` (``encircle report --full``) or ``default``."""
    if ctx.quick:
        return "quick"
    return "full" if ctx.full else "default"


def _plan(base: dict[str, Any], fault: str, seeds: int, localization: str,
          levels: list[float] | None, ctx: Context) -> list[Any]:
    from analysis.campaign import plan

    seed0 = int(ctx.rng(f"campaign {fault}").integers(0, 10**6))
    return plan(base, fault, range(seed0, seed0 + seeds), levels=levels,
                localization=localization)


def _task_key(task: Any) -> tuple:
    """What a run depends on (the bases here are the one mapping, compared by identity)."""
    return (id(task.base), task.fault, task.level, task.seed, task.localization, task.tol,
            task.hold, task.sweep_key, task.sweep_value)


def _run_all(jobs: list[list[Any]], executor: str
             ) -> tuple[list[list[dict[str, Any]]], list[list[float]]]:
    """Every campaign's tasks in one map (one cluster, no core idle between campaigns),
    each distinct task once (the target-speed curve's default level repeats seeds of the
    target-speed campaign); the rows, and each run's wall-clock seconds on its worker,
    split back per campaign (a row depends on its task alone)."""
    from analysis.campaign import run_campaign

    unique: dict[tuple, Any] = {}
    for tasks in jobs:
        for t in tasks:
            unique.setdefault(_task_key(t), t)
    keys = list(unique)
    rows, timings = run_campaign(list(unique.values()), executor=executor) if keys else (
        [], {"run_seconds": []})
    row_of = dict(zip(keys, rows, strict=True))
    seconds_of = dict(zip(keys, timings["run_seconds"], strict=True))
    seconds: list[list[float]] = []
    for tasks in jobs:  # a repeated task's seconds go to the campaign that ran it first
        seconds.append([seconds_of.pop(k) for t in tasks if (k := _task_key(t)) in seconds_of])
    return [[row_of[_task_key(t)] for t in tasks] for tasks in jobs], seconds


def cost_table(names: list[str], seconds: list[list[float]]) -> str:
    """Where a campaign's time goes: per campaign, its runs' median and total seconds on
    the workers (wall-clock of each run, the worker's CPU while it has a core) and the
    total's share."""
    totals = [sum(s) for s in seconds]
    grand = sum(totals) or 1.0
    rows = [(name, len(s), round(float(np.median(s)), 2) if s else None, round(total, 1),
             f"{100 * total / grand:.1f}%")
            for name, s, total in zip(names, seconds, totals, strict=True)]
    return table(("campaign", "runs", "median run [s]", "total [s]", "share"), rows)


def _summary(rows: list[dict[str, Any]], tasks: list[Any], seeds: int) -> dict[str, Any]:
    from analysis.campaign import FAULTS, summarize

    t = tasks[0]
    meta = {"seeds": seeds, "localization": t.localization, "duration_s": t.base["duration"],
            "tol": t.tol, "hold_s": t.hold, "sweep_key": None}
    return summarize(rows, FAULTS[t.fault], meta)


def build(ctx: Context) -> SectionResult:
    """Run the campaigns of this report mode and tabulate them.

    Parameters
    ----------
    ctx
        The report being built (its mode picks the :data:`SIZES` entry).

    Returns
    -------
    Markdown with the table per fault, the recovery-time figure, the breakdown curve, and
    the faults not run (with their reasons, listed as missing inputs).
    """
    from analysis.campaign import FAULTS, campaign_base, check_supported
    from encircle_core.errors import ConfigError
    from encircle_core.sim.scenario import load_scenario

    which = mode(ctx)
    size = SIZES[which]
    base = campaign_base(load_scenario("paper-fig4"), size.duration)
    names = list(FAULTS) if size.faults is None else list(size.faults)
    rows_by_fault, stats, missing, unsupported = {}, [], [], []
    jobs: dict[str, list[Any]] = {}
    for name in names:
        try:
            check_supported(FAULTS[name], base)
        except ConfigError as exc:
            unsupported.append((name, str(exc)))
            missing.append(f"campaign {name}")
            continue
        jobs[name] = _plan(base, name, size.seeds, size.localization, None, ctx)
    curve_tasks = _plan(base, "target-speed", size.curve_seeds, size.curve_localization,
                        list(size.curve_levels), ctx)
    (*fault_rows, curve_rows), seconds = _run_all([*jobs.values(), curve_tasks],
                                                  size.executor)
    curve = _summary(curve_rows, curve_tasks, size.curve_seeds)
    for (name, tasks), rows in zip(jobs.items(), fault_rows, strict=True):
        f = FAULTS[name]
        summary = _summary(rows, tasks, size.seeds)
        rows_by_fault[name] = rows
        g = summary["levels"][0]
        q = g["recovery_time_quantiles_s"] or {}
        lo, hi = g["success_rate_wilson95"]
        stats.append((name, f"{f.default:g} {f.unit}", f.magnitude, g["runs"],
                      g["success_rate"], f"{lo:.3f}-{hi:.3f}", q.get("q0"), q.get("q50"),
                      q.get("q90"), q.get("q100"), max(g["worst_final_err_rel"].values())))
    rec_png = _recovery_figure(ctx, rows_by_fault)
    curve_png = _curve_figure(ctx, curve)
    md = [f"## {TITLE}",
          f"Campaign size in this report ({which} mode): "
          f"{size.seeds} seed(s) per fault at its default magnitude, "
          f"{size.localization} localization, {size.duration:g} s runs of `paper-fig4` "
          f"(its events dropped, start poses jittered per seed), on {size.executor}; the "
          f"breakdown curve: {len(size.curve_levels)} target speeds x {size.curve_seeds} "
          f"seed(s), {size.curve_localization} localization. "
          "`encircle campaign --fault NAME --seeds K` reruns any row.",
          "A run succeeds when radius, spacing **and phase gaps** are all within the "
          "fault's tolerance (2%; 10% for target-speed) of R, 2R sin(pi/n) and 2 pi/n over "
          "the last 10 s; its recovery time runs from the fault (or from t = 0 for faults "
          "present from the start) to the start of that final in-band stretch.",
          table(("fault", "default", "magnitude", "runs", "success rate",
                 "Wilson 95% interval", "recovery min [s]", "median [s]", "q90 [s]",
                 "max [s]", "worst final error [rel]"), stats),
          _below_sentence(stats),
          "### Failed seeds",
          failed_seeds(rows_by_fault, size),
          *join_views(jobs, rows_by_fault),
          image(ctx, rec_png, "recovery times per fault"),
          "### Target-speed breakdown",
          table(("target speed / robot speed", "runs", "success rate", "median recovery [s]",
                 "worst final radius error [rel]"),
                [(g["level"], g["runs"], g["success_rate"],
                  (g["recovery_time_quantiles_s"] or {}).get("q50"),
                  g["worst_final_err_rel"]["radius_err"]) for g in curve["levels"]]),
          image(ctx, curve_png, "success rate against target speed"),
          _breakdown_sentence(curve),
          "### What the campaigns cost",
          "Each run's seconds on its worker (one run per worker at a time), summed per "
          "campaign (a run two campaigns share, the curve's default level, is counted "
          "once, in the first):",
          cost_table([*jobs, "target-speed curve"], seconds)]
    if unsupported:
        md += ["### Faults not run", "\n".join(f"- `{n}`: {why}." for n, why in unsupported)]
    figs = [ctx.rel(rec_png), ctx.rel(curve_png)]
    return SectionResult("\n\n".join(md), figs, missing)


def rerun_command(fault: str, seed: int, size: Size) -> str:
    """The ``encircle campaign`` line that re-runs one seed of this report's campaign of
    ``fault`` (its row of ``results.csv`` comes out the same)."""
    return (f"encircle campaign --fault {fault} --first-seed {seed} --seeds 1 "
            f"--localization {size.localization} --duration {size.duration:g} "
            f"--out runs/{fault}-seed{seed}")


def failed_seeds(rows_by_fault: dict[str, list[dict[str, Any]]], size: Size) -> str:
    """One Markdown bullet per failed run: fault, seed, its final errors, the command."""
    lines = []
    for name, rows in rows_by_fault.items():
        for r in rows:
            if not r["success"]:
                errs = ", ".join(f"{k.removesuffix('_err')} {100 * r[k]:.2g}%"
                                 for k in ("radius_err", "spacing_err", "phase_err"))
                lines.append(f"- `{name}` seed {r['seed']} (final errors: {errs}): "
                             f"`{rerun_command(name, r['seed'], size)}`")
    return "\n".join(lines) if lines else "Every run of every fault succeeded."


def join_views(jobs: dict[str, list[Any]], rows_by_fault: dict[str, list[dict[str, Any]]]
               ) -> list[str]:
    """For the faults that put a robot in by a join, its runs and failures by whether it
    and the target saw each other at the join (:mod:`analysis.campaign.visibility`):
    a heading and a table, or nothing when no such fault ran."""
    from analysis.campaign.visibility import CASES, view_table

    found = [(name, view_table(jobs[name], rows)) for name, rows in rows_by_fault.items()]
    found = [(name, t) for name, t in found if t]
    if not found:
        return []
    body = [(name, case, runs, failed) for name, t in found for case, runs, failed in t]
    mutual = sum(f for _, c, _, f in body if c == CASES[0])
    failed = sum(f for *_, f in body)
    return ["### Why (re)joining robots fail",
            "A robot's own filter on the target starts from a registration of the two "
            "scans: the robot and the target must see each other (range and field of view "
            "of the laser, at the join). Without that view it localizes through a teammate "
            "when the two see each other, as the paper's localizer works within a weakly "
            "connected subnet of the detection graph (docs/architecture.md, \"Campaigns "
            "at scale\"); the table counts the view with the target only.",
            table(("fault", "at the join", "runs", "failed"), body),
            f"Of the {failed} failed runs of these faults, {failed - mutual} began without "
            "that mutual view."]


def _below_sentence(stats: list[tuple]) -> str:
    low = [f"{s[0]} ({100 * s[4]:.0f}%)" for s in stats if s[4] < 0.95]
    return (f"Below 95% success at the default magnitude: {', '.join(low)}; the fault's "
            "`--list-faults` description states what was measured about its limit."
            if low else "Every fault succeeded in at least 95% of its runs.")


def _breakdown_sentence(curve: dict[str, Any]) -> str:
    bad = [g["level"] for g in curve["levels"] if g["success_rate"] < 0.5]
    good = [g["level"] for g in curve["levels"] if g["success_rate"] >= 0.5]
    if not bad:
        return f"Encirclement held at every speed tried (up to {fmt(max(good))} x)."
    first = min(bad)
    below = [lv for lv in good if lv < first]
    return (f"Encirclement breaks down (success below 50%) from {fmt(first)} x the robots' "
            f"speed on; it held up to {fmt(max(below))} x." if below else
            f"Encirclement failed already at the slowest speed tried ({fmt(first)} x).")


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _recovery_figure(ctx: Context, rows_by_fault: dict[str, list[dict]]) -> Path:
    path = ctx.figure("campaign_recovery.png")
    names = list(rows_by_fault)
    data = [[r["recovery_time"] for r in rows_by_fault[n] if r["success"]] or [float("nan")]
            for n in names]
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.boxplot(data, positions=range(len(names)))
    ax.set_xticks(range(len(names)), names, rotation=20)
    ax.set_ylabel("recovery time [s]")
    ax.set_title("recovery time of the successful runs, per fault")
    return _save(fig, path)


def _curve_figure(ctx: Context, curve: dict[str, Any]) -> Path:
    path = ctx.figure("campaign_target_speed.png")
    lv = [g["level"] for g in curve["levels"]]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.semilogx(lv, [g["success_rate"] for g in curve["levels"]], "o-")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("target speed / robots' speed on the circle")
    ax.set_ylabel("success rate")
    return _save(fig, path)
