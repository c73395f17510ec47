"""Section: gains designed with casadi/IPOPT (``analysis.design``) against the hand-picked
gains. First the laser loop: the stored validations of ``encircle design SCENARIO --quick
--validate 10`` (``docs/design-validation/*.json``, 60 laser runs, too many for a report
build; the report reads them, draws their figures and states their verdicts). Then
``paper-fig4`` designed now against its measured localization error, simulated with ideal
localization up to the first event and with the laser over a shorter stretch: settle
times to the 2% band of every formation quantity, peak wheel speeds against the limit,
the formation errors, the wheel speeds and the pole maps side by side.

The quick report designs on the coarse grid (:meth:`DesignOptions.quick`, the loop at
4 dt over 60 s); the full report refines that design on the exact grid (the loop at dt up
to the first event), started from the coarse optimum.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from analysis.report.base import Context, SectionResult, fmt, image, missing_note, table

#: The stored laser-loop validations (one JSON per scenario, as `--validate` writes them).
VALIDATIONS = Path(__file__).resolve().parents[2] / "docs" / "design-validation"

TITLE = "Gain design: designed against hand-picked gains"
SCENARIO = "paper-fig4"
LASER_SECONDS = {False: 200.0, True: 60.0}  # laser validation: full report, --quick


def _rows(summary: dict[str, Any]) -> list[tuple[Any, ...]]:
    rows = []
    for label in ("hand-picked", "designed"):
        s = summary[label]
        per = s["per_quantity"]
        rows.append((label, s["localization"], f"{s['duration']:.0f} s", s["settle_time"],
                     *(per.get(k) for k in sorted(per)), s["peak_wheel_speed"],
                     s["max_wheel_speed"]))
    return rows


def _quantities(summary: dict[str, Any]) -> list[str]:
    return sorted(summary["designed"]["per_quantity"])


def _validation_rows(summary: dict[str, Any]) -> list[tuple[Any, ...]]:
    from analysis.design.laser_validation import settled_by_text

    rows = []
    for w in summary["windows"]:
        cells = []
        for key in ("settle_time", "radius", "spacing", "angular_speed"):
            c = w[key]
            scale, unit = (1.0, "") if key == "settle_time" else (100.0, "")
            cells.append(f"{scale * c['mean']:+.3g}{unit} [{scale * c['low']:.3g}, "
                         f"{scale * c['high']:.3g}]")
        rows.append((f"{w['start']:.0f}-{w['end']:.0f} s", w["n"],
                     f"{w['settled']['designed']}/{w['settled']['hand-picked']}",
                     settled_by_text(w) or "not recorded", *cells))
    return rows


def laser_validations(ctx: Context) -> tuple[list[str], list[Path], list[str]]:
    """Markdown, figures and errors of the stored laser-loop validations (module notes);
    a FAIL verdict is reported as it is, not as an error of the build."""
    from analysis.design.robust_figures import plot_validation

    files = sorted(VALIDATIONS.glob("*.json"))
    if not files:
        return [missing_note("laser-loop validation", f"no stored validation in "
                             f"{VALIDATIONS.name}/")], [], []
    md, figs = ["### In the laser loop (stored validations)", "",
                "Settle time: until every formation quantity stays within 2%, the angular "
                "speed against the steady state its own loop predicts (Omega / (1 + K_phi "
                "d) with a radio delay d, each gain set with its K_phi); the steady-state "
                "errors against the paper's values.", ""], []
    header = ("window", "n", "settled (designed/hand)", "settle time set by (designed/hand)",
              "settle time [s]", "radius [%]",
              "spacing [%]", "angular speed [%]")
    for f in files:
        summary = json.loads(f.read_text())
        v = summary["verdict"]
        g = ", ".join(f"{k}={val:.3g}" for k, val in summary["gains"]["designed"].items())
        md += [f"**{summary['scenario']}** ({summary.get('duration', 0):g} s runs), seeds "
               f"{summary['seeds'][0]}-{summary['seeds'][-1]}"
               f" ({summary['method']}; designed - hand-picked, errors in % of the expected "
               f"value), designed gains {g}; {summary['wall_s']:.0f} s wall, "
               f"{summary['cpu_s']:.0f} s CPU: **{'PASS' if v['pass'] else 'FAIL'}**"
               + ("" if v["pass"] else " (" + "; ".join(v["reasons"]) + ")"), "",
               table(header, _validation_rows(summary)), ""]
        fig = plot_validation(summary, ctx.figure(f"design-validation-{f.stem}.png"))
        figs.append(fig)
        md += [image(ctx, fig, f"paired differences, {summary['scenario']}"), ""]
    return md, figs, []


def build(ctx: Context) -> SectionResult:
    """Design the gains of ``paper-fig4``, validate them by simulation, plot both.

    Parameters
    ----------
    ctx
        The report being built; ``--quick`` keeps the coarse design and a 60 s laser run.

    Returns
    -------
    Markdown with the stored laser-loop validations first (their intervals, verdicts and
    figures), then the gains designed now, the solver's status, the settle times and peak
    wheel speeds of both gain sets (ideal and laser), and four figures.
    """
    import encircle_core as ec
    from analysis.design import (
        DesignOptions,
        compare_gains,
        plot_formation_errors,
        plot_pole_map,
        plot_wheel_speeds,
        validation_summary,
    )
    from analysis.design.noise import measured_noise
    from analysis.design.robust import robust_design

    sc = ec.load_scenario(SCENARIO)
    noise = measured_noise(sc)
    robust = robust_design(sc, noise, DesignOptions.quick(sc))
    res = robust.result
    grid = "coarse grid (loop at 4 dt, 60 s)"
    if not ctx.quick:
        robust = robust_design(sc, noise, DesignOptions(), start=res.gains)
        res = robust.result
        grid = "exact grid (loop at dt, up to the first event), from the coarse optimum"
    errors: list[str] = []
    ideal = compare_gains(sc, res.gains, localization="ideal")
    laser = compare_gains(sc, res.gains, localization="laser",
                          duration=LASER_SECONDS[ctx.quick], seed=ctx.seed)
    s_ideal, s_laser = validation_summary(ideal), validation_summary(laser)
    for label, s in (("ideal", s_ideal), ("laser", s_laser)):
        for gains in ("hand-picked", "designed"):
            peak, limit = s[gains]["peak_wheel_speed"], s[gains]["max_wheel_speed"]
            if peak > limit * (1 + 1e-9):
                errors.append(f"design: {gains} gains exceed the wheel limit with {label} "
                              f"localization ({peak:.4g} > {limit} m/s)")
    if not s_ideal["designed_sooner"]:
        errors.append("design: the designed gains do not settle sooner than the hand-picked "
                      "ones (ideal localization)")
    figs = [plot_formation_errors(ideal, ctx.figure("design-errors-ideal.png")),
            plot_formation_errors(laser, ctx.figure("design-errors-laser.png")),
            plot_wheel_speeds(ideal, ctx.figure("design-wheels-ideal.png")),
            plot_pole_map(sc, {"hand-picked": {"K_rho": sc.planner.K_rho,
                                               "K_phi": sc.planner.K_phi,
                                               "Kp": sc.tracker.Kp, "Kd": sc.tracker.Kd},
                               "designed": res.gains}, ctx.figure("design-poles.png"))]
    solver = res.solver
    hand = {"K_rho": sc.planner.K_rho, "K_phi": sc.planner.K_phi, "Kp": sc.tracker.Kp,
            "Kd": sc.tracker.Kd}
    gain_rows = [(name, hand[name], res.gains[name]) for name in sorted(res.gains)]
    q = _quantities(s_ideal)
    header = ("gains", "localization", "run", "settle time [s]",
              *(f"{k.replace('_', ' ')} [s]" for k in q), "peak wheel speed [m/s]", "limit [m/s]")
    val_md, val_figs, val_errors = laser_validations(ctx)
    errors += val_errors
    figs = val_figs + figs
    steady = ", ".join(f"{q.replace('_', ' ')} {robust.steady[q]:.3%} against "
                       f"{robust.steady_hand_picked[q]:.3%}" for q in robust.steady)
    md = [
        f"## {TITLE}",
        "",
        *val_md,
        f"### {SCENARIO}, designed in this build",
        "",
        f"Designed against {noise.describe()}. Predicted steady-state errors (bound): "
        f"{steady}.",
        "",
        f"`encircle design {SCENARIO}` transcribes the closed loop (exosystem, flatness map, "
        "DFL, unicycle) with casadi and solves for the gains with IPOPT under the wheel-speed "
        "and turn-rate limits and the sampled-data stability bound at dt. This build used the "
        f"{grid}. Solver: {solver.get('return_status')} after {solver.get('iterations')} "
        f"iterations ({fmt(solver.get('time_s'))} s). Objective {fmt(res.objective)} "
        f"against {fmt(res.objective_start)} for the hand-picked gains; predicted settle "
        f"time {fmt(res.predicted.get('settle_time'))} s.",
        "",
        table(("gain", "hand-picked", "designed"), gain_rows),
        "",
        "Settle time: the last time any formation quantity is outside its 2% band "
        "(distance to the target against R, consecutive distance against 2R sin(pi/n), "
        "phase gaps, angular speed), before the first event.",
        "",
        table(header, _rows(s_ideal) + _rows(s_laser)),
        "",
        image(ctx, figs[-4], "formation errors, designed vs hand-picked, ideal localization"),
        "",
        image(ctx, figs[-3], "formation errors, designed vs hand-picked, laser localization"),
        "",
        image(ctx, figs[-2], "wheel speeds against the limit, ideal localization"),
        "",
        image(ctx, figs[-1], "pole maps of the linearized error dynamics, both gain sets"),
    ]
    return SectionResult("\n".join(md), figures=[ctx.rel(f) for f in figs], errors=errors)
