# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 · Gain design with casadi
#
# `analysis.design.design_gains` transcribes the closed loop of a scenario's first stretch
# (exosystem, flatness map, DFL and unicycle, from its initial poses) with the gains
# `K_rho, K_phi, Kp, Kd` as decision variables, minimizes a time-weighted formation error
# under the wheel-speed and turn-rate limits, the sampled-data stability condition at
# `dt` and, for Version 2, `K_phi s >= 1`, and solves it with IPOPT. Pick a scenario and a
# wheel-speed limit: the designed gains are compared with the hand-picked ones in
# simulation (ideal localization) up to the first event: the time to enter the 2% band of
# `R` and of `2 R sin(pi/n)` and the peak wheel speed (`analysis.design.validate`).
#
# Quick mode designs `paper-fig4` once on the coarse grid (`DesignOptions.quick`) and does
# not wait for the widgets; otherwise the design is on the exact grid at `dt`.

# %%
import html
import tempfile
from pathlib import Path

import ipywidgets as widgets
from IPython.display import HTML, display

import encircle_core as ec
from analysis.design import (
    DesignError,
    DesignOptions,
    compare_gains,
    design_gains,
    plot_formation_errors,
    plot_pole_map,
    plot_wheel_speeds,
    validation_summary,
)
from analysis.notebook_support import html_table, panel, quick_mode

QUICK = quick_mode()
OUT = Path(tempfile.mkdtemp(prefix="encircle-design-"))


# %%
def compare(name, max_wheel_speed):
    """Design gains for ``name`` at the given wheel limit and compare them in simulation;
    returns the summary and the HTML panel."""
    try:
        base = ec.load_scenario(name)
        robot = {**base.robot.model_dump(), "max_wheel_speed": float(max_wheel_speed)}
        sc = base.replace(robot=robot)
        res = design_gains(sc, DesignOptions.quick(sc) if QUICK else None)
    except (ec.ConfigError, DesignError) as exc:
        return None, panel(f"<p><b>not designed:</b> {html.escape(str(exc))}</p>")
    parts = [html_table(["solver", "value"], sorted(res.solver.items()), caption="IPOPT"),
             html_table(["gain", "hand-picked", "designed"],
                        [(g, getattr(sc.planner if g.startswith("K_") else sc.tracker, g), v)
                         for g, v in res.gains.items()], caption="gains")]
    runs = compare_gains(sc, res.gains)
    summary = validation_summary(runs)
    rows = [(label, summary[label]["settle_time"], res.predicted["settle_time"]
             if label == "designed" else None, summary[label]["peak_wheel_speed"],
             summary[label]["max_wheel_speed"]) for label in runs]
    parts.append(html_table(
        ["gains", "settle time (2% band) [s]", "predicted by the design [s]",
         "peak wheel speed [m/s]", "limit [m/s]"], rows,
        caption=f"{name}, simulated up to the first event "
                f"({summary['designed']['duration']:.0f} s); designed sooner: "
                f"{summary['designed_sooner']}"))
    out = OUT / name
    out.mkdir(parents=True, exist_ok=True)
    parts += [plot_formation_errors(runs, out / "errors.png"),
              plot_wheel_speeds(runs, out / "wheels.png"),
              plot_pole_map(sc, {"hand-picked": {}, "designed": res.gains}, out / "poles.png")]
    return summary, panel(*parts)


controls = {
    "name": widgets.Dropdown(options=ec.builtin_names(), value="paper-fig4",
                             description="scenario"),
    "max_wheel_speed": widgets.FloatSlider(value=0.3, min=0.05, max=0.6, step=0.01,
                                           description="wheel limit", continuous_update=False),
}

# %%
if QUICK:
    summary, page = compare("paper-fig4", 0.3)
    display(HTML(page))
else:
    display(widgets.VBox(list(controls.values())))
    handle = display(HTML(compare(**{k: w.value for k, w in controls.items()})[1]),
                     display_id=True)

    def on_change(change):
        handle.update(HTML(compare(**{k: w.value for k, w in controls.items()})[1]))

    for w in controls.values():
        w.observe(on_change, "value")
