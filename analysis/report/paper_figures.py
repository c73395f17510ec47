"""Section 2: the paper's Figs. 3-5 reproduced from our simulator, and the Fig. 5 steady
state (consecutive distance 2R sin(pi/n), distance to target R, angular speed Omega) beside
what our runs measure."""

from __future__ import annotations

from typing import Any

import numpy as np

from analysis.report.base import Context, SectionResult, image, missing_note, table

TITLE = "2. The paper's figures, reproduced"

# What the paper prints for the experiment of Figs. 4-5 (Sec. 6): the numbers we compare to.
PAPER_FIG4 = {"version": 1, "R": 0.5, "Omega": 0.06,
              "events": [(200.0, "join"), (310.0, "kidnap"), (600.0, "kidnap")]}
# (scenario, paper figure, duration in --quick or None for the full length, localization):
# the experiments (Figs. 4-6) with the laser in the loop, as the paper's robots ran them;
# Fig. 3 is the reference trajectories alone (no sensing involved)
RUNS = (("paper-fig3", "Fig. 3", None, "ideal"), ("paper-fig4", "Figs. 4-5", 300.0, "laser"),
        ("paper-fig6", "Fig. 6", 120.0, "laser"))


def _simulate(ctx: Context, name: str, quick_duration: float | None,
              localization: str) -> tuple[Any, Any]:
    from encircle_core.sim.runfile import read_run, save_run
    from encircle_core.sim.scenario import load_scenario
    from encircle_core.sim.simulate import simulate

    scenario = load_scenario(name)
    run = simulate(scenario, duration=quick_duration if ctx.quick else None,
                   localization=localization, seed=ctx.seed)
    save_run(run, ctx.root / "runs" / name)
    return run, read_run(ctx.root / "runs" / name)


def window_means(arrays: dict[str, np.ndarray], window: dict[str, Any]) -> dict[str, float]:
    """Mean over a steady-state window (and over the robots active at its end) of the
    consecutive distance, the distance to the target and the angular speed."""
    from encircle_core.sim.metrics import formation_series

    t = arrays["t"]
    s = formation_series(t, arrays["pose"], arrays["active"], arrays["target"])
    ks = np.flatnonzero((t >= window["start"] - 1e-9) & (t <= window["end"] + 1e-9))
    on = arrays["active"][ks[-1]]
    return {key: float(np.nanmean(s[key][ks][:, on])) if on.sum() else float("nan")
            for key in ("gap_dist", "rho", "phase_rate")}


def steady_state_table(arrays: dict[str, np.ndarray], windows: list[dict[str, Any]],
                       R: float, Omega: float) -> str:
    """Rows per window and quantity: the paper's value, our mean, our worst relative error
    (from the run's metrics)."""
    rows = []
    for w in windows:
        n = w["n"]
        means = window_means(arrays, w)
        span = f"{w['start']:.0f}-{w['end']:.0f} s"
        if n >= 2:
            rows.append((span, n, "consecutive distance [m]", "2R sin(pi/n)",
                         2 * R * np.sin(np.pi / n), means["gap_dist"],
                         f"{w['consecutive_distance_max_rel_err']:.2e}"))
        rows.append((span, n, "distance to target [m]", "R", R, means["rho"],
                     f"{w['target_distance_max_rel_err']:.2e}"))
        rows.append((span, n, "angular speed [rad/s]", "Omega", Omega, means["phase_rate"],
                     f"{w['angular_speed_max_rel_err']:.2e}"))
    return table(("window", "n", "quantity", "paper's formula", "paper's value",
                  "ours (mean)", "ours: max rel. error"), rows)


def estimation_table(run: Any) -> str:
    """Per robot: the time of its first fix, the RMS errors of its rho and phase estimates
    after it, how often its filter on the target held the true hypothesis dominant, and
    how many hypotheses its filters held (median and largest over the run)."""
    loc = run.metrics.get("localization", {})
    first = loc.get("first_estimate_time", {})
    per = {str(p["observer"]): p for p in
           loc.get("true_hypothesis", {}).get("target", {}).get("pairs", [])}
    from encircle_core.sim.estimation_metrics import estimation_errors

    e_rho, e_phi = estimation_errors(run.arrays)
    hyps = run.arrays.get("hypotheses", np.full(e_rho.shape, np.nan))
    rows = []
    for c, rid in enumerate(run.ids):
        held = hyps[np.isfinite(hyps[:, c]), c]
        ok = np.isfinite(e_rho[:, c])
        r_rho = float(np.sqrt(np.mean(e_rho[ok, c] ** 2))) if ok.any() else None
        r_phi = float(np.sqrt(np.mean(e_phi[ok, c] ** 2))) if ok.any() else None
        rows.append((rid, first.get(str(rid)), None if r_rho is None else 100 * r_rho,
                     None if r_phi is None else float(np.degrees(r_phi)),
                     per.get(str(rid), {}).get("fraction"),
                     f"{np.median(held):.0f} / {held.max():.0f}" if held.size else None))
    whole = loc.get("true_hypothesis", {}).get("target", {}).get("overall")
    return (table(("robot", "first fix [s]", "rho RMS error [cm]", "phase RMS error [deg]",
                   "true hypothesis dominant (target filter)",
                   "hypotheses held (median / max)"), rows)
            + "\n\nTrue hypothesis dominant over all target filters: "
            + ("-" if whole is None else f"{100 * whole:.2f}% of the scan steps after the "
               "first fix") + ".")


def _scenario_vs_paper(planner: dict[str, Any], events: list[dict[str, Any]]) -> str:
    ours = [(float(e["time"]), e["kind"]) for e in events]
    same = (planner["version"] == PAPER_FIG4["version"] and planner["R"] == PAPER_FIG4["R"]
            and planner.get("Omega") == PAPER_FIG4["Omega"]
            and ours[:len(PAPER_FIG4["events"])] == PAPER_FIG4["events"][:len(ours)])
    paper_ev = ", ".join(f"{k} at {t:.0f} s" for t, k in PAPER_FIG4["events"])
    ours_ev = ", ".join(f"{k} at {t:.0f} s" for t, k in ours) or "none in this run"
    return table(("", "paper (Sec. 6)", "our scenario `paper-fig4`"),
                 [("version", PAPER_FIG4["version"], planner["version"]),
                  ("R [m]", PAPER_FIG4["R"], planner["R"]),
                  ("Omega [rad/s]", PAPER_FIG4["Omega"], planner.get("Omega")),
                  ("events", paper_ev, ours_ev),
                  ("matches", "", "yes" if same else "**no**")])


def build(ctx: Context) -> SectionResult:
    """Simulate ``paper-fig3`` and ``paper-fig4``, plot them, tabulate the steady states.

    Parameters
    ----------
    ctx
        The report being built; in quick mode ``paper-fig4`` is cut at 300 s (the join
        only) and the table says so.

    Returns
    -------
    Markdown with the trajectory figures, the Fig. 5 panels and the steady-state table;
    the runs are kept in ``runs/<scenario>/`` of the report.
    """
    from analysis.plots import plot_estimation, plot_fig5, plot_trajectories

    md = [f"## {TITLE}",
          "Figs. 4-6 with the laser in the loop, as the paper's robots ran them: every robot "
          "and the cooperating target scan at 10 Hz, detect the anonymous markers, exchange "
          "detections and odometry by radio, and each robot steers from its own estimate "
          "of its pose about the target (mutual localization with a multi-EKF per heard "
          "carrier), standing still until it has one (turning in place to search after "
          "5 s). Fig. 3 is the reference trajectories alone. Unicycles with wheel-speed "
          "saturation, tracked by the DFL controller. The run files are in "
          "`runs/<scenario>/` (`run.npz`, `run.json`)."]
    figures: list[str] = []
    missing: list[str] = []
    from encircle_core.errors import ConfigError

    for name, fig, quick_duration, localization in RUNS:
        try:
            run, (arrays, info) = _simulate(ctx, name, quick_duration, localization)
        except ConfigError as exc:
            md.append(f"### {fig}: `{name}`")
            md.append(missing_note(f"scenario `{name}`", f"{exc}; the paper's {fig} is "
                                   "not reproduced yet."))
            missing.append(name)
            continue
        T = float(arrays["t"][-1])
        md.append(f"### {fig}: `{name}` ({T:.0f} s simulated, {localization} localization"
                  + (", shortened by --quick" if ctx.quick and quick_duration else "") + ")")
        md.append(info["scenario"].get("description", ""))
        traj = plot_trajectories(arrays, info, ctx.figure(f"{name}-trajectories.png"))
        md.append(image(ctx, traj, f"{name}: trajectories, numbered snapshots (paper {fig})"))
        figures.append(ctx.rel(traj))
        planner = info["scenario"]["planner"]
        if name == "paper-fig4":
            panels = plot_fig5(arrays, info, ctx.figure(f"{name}-fig5.png"))
            md.append(image(ctx, panels, f"{name}: the Fig. 5 quantities; dashed: the "
                          "paper's expected value for the current n"))
            figures.append(ctx.rel(panels))
            md.append("Paper's experiment beside our scenario:")
            md.append(_scenario_vs_paper(planner, info["events"]))
        if localization == "laser":
            est = plot_estimation(arrays, info, ctx.figure(f"{name}-estimation.png"))
            md.append(image(ctx, est, f"{name}: on-board estimation errors per robot"))
            figures.append(ctx.rel(est))
            md.append(estimation_table(run))
        windows = run.metrics.get("windows", [])
        md.append(f"Steady state over the last {run.metrics.get('window_seconds', 0):.0f} s "
                  "before each event and at the end. The paper gives the formulas; its values "
                  "use the paper's R and Omega for Figs. 4-5 and our scenario's for Fig. 3 "
                  "(the paper prints none for it):")
        if windows:
            ref = PAPER_FIG4 if name == "paper-fig4" else planner  # Fig. 3 prints no gains
            md.append(steady_state_table(arrays, windows, ref["R"],
                                         float(ref.get("Omega") or float("nan"))))
        else:
            md.append(missing_note("steady-state windows", "the run is shorter than one "
                                   "window"))
    return SectionResult("\n\n".join(md), figures=figures, missing=missing)
