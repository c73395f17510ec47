"""Section: gains designed with casadi/IPOPT (``analysis.design``) against the hand-picked
gains of ``paper-fig4``, simulated with ideal localization up to the first event and with
the laser over a shorter stretch: settle times to the 2% band of every formation quantity,
peak wheel speeds against the limit, the formation errors, the wheel speeds and the pole
maps side by side.

The quick report designs on the coarse grid (:meth:`DesignOptions.quick`, the loop at
4 dt over 60 s); the full report refines that design on the exact grid (the loop at dt up
to the first event), started from the coarse optimum.
"""

from __future__ import annotations

from typing import Any

from analysis.report.base import Context, SectionResult, fmt, image, table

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


def build(ctx: Context) -> SectionResult:
    """Design the gains of ``paper-fig4``, validate them by simulation, plot both.

    Parameters
    ----------
    ctx
        The report being built; ``--quick`` keeps the coarse design and a 60 s laser run.

    Returns
    -------
    Markdown with the gains, the solver's status, the settle times and peak wheel speeds
    of both gain sets (ideal and laser), and three figures.
    """
    import encircle_core as ec
    from analysis.design import (
        DesignOptions,
        compare_gains,
        design_gains,
        plot_formation_errors,
        plot_pole_map,
        plot_wheel_speeds,
        validation_summary,
    )

    sc = ec.load_scenario(SCENARIO)
    res = design_gains(sc, DesignOptions.quick(sc))
    grid = "coarse grid (loop at 4 dt, 60 s)"
    if not ctx.quick:
        res = design_gains(sc, DesignOptions(), start=res.gains)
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
    md = [
        f"## {TITLE}",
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
        image(ctx, figs[0], "formation errors, designed vs hand-picked, ideal localization"),
        "",
        image(ctx, figs[1], "formation errors, designed vs hand-picked, laser localization"),
        "",
        image(ctx, figs[2], "wheel speeds against the limit, ideal localization"),
        "",
        image(ctx, figs[3], "pole maps of the linearized error dynamics, both gain sets"),
    ]
    return SectionResult("\n".join(md), figures=[ctx.rel(f) for f in figs], errors=errors)
