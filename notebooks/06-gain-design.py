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
# `analysis.design.design_gains` transcribes the closed loop (exosystem, flatness map,
# DFL and unicycle, from the scenario's initial poses) with the gains as decision
# variables, minimizes a time-weighted formation error under the wheel-speed limit, the
# sampled-data stability condition at `dt` and, for Version 2, `K_phi s >= 1`, and solves
# it with IPOPT. Here: pick a scenario and a wheel-speed limit, design, and compare the
# designed gains with the hand-picked ones in simulation (ideal localization) up to the
# first event: the time to enter the 2% band of `R` and of `2 R sin(pi/n)`
# (`analysis.studies.validation.settle_time`) and the peak wheel speed.
#
# Quick mode designs `paper-fig4` once and does not wait for the widgets.

# %%
import html
import tempfile
from pathlib import Path

import ipywidgets as widgets
import numpy as np
from IPython.display import HTML, display

import encircle_core as ec
from analysis import plot_run
from analysis.design import design_gains
from analysis.notebook_support import html_table, panel, quick_mode
from analysis.studies.validation import settle_time
from analysis.tuning import wheel_speeds

QUICK = quick_mode()
OUT = Path(tempfile.mkdtemp(prefix="encircle-design-"))


# %%
def first_event(sc):
    times = [e.time for e in sc.events if e.time > 0]
    return min(times) if times else sc.duration


def compare(name, max_wheel_speed):
    """Design gains for ``name`` at the given wheel limit, compare them in simulation;
    returns the comparison rows and the HTML panel."""
    try:
        base = ec.load_scenario(name)
        robot = {**base.robot.model_dump(), "max_wheel_speed": float(max_wheel_speed)}
        sc = base.replace(robot=robot)
        design = design_gains(sc)
    except ec.ConfigError as exc:
        return None, panel(f"<p><b>not designed:</b> {html.escape(str(exc))}</p>")
    gains, solver = design["gains"], design["solver"]
    parts = [html_table(["solver", "value"], sorted(solver.items()), caption="IPOPT")]
    figures = []
    designed = sc.with_gains(**gains)
    horizon = first_event(sc)
    rows = []
    for label, s in (("hand-picked", sc), ("designed", designed)):
        run = ec.simulate(s, duration=horizon, localization="ideal")
        wheels = wheel_speeds(run)
        p, tr = run.scenario.planner, run.scenario.tracker
        rows.append((label, p.K_rho, p.K_phi, tr.Kp, tr.Kd, settle_time(run),
                     float(np.nanmax(wheels)), run.scenario.robot.max_wheel_speed))
        figures += plot_run(run, OUT / f"{name}-{label}")
    parts.append(html_table(
        ["gains", "K_rho", "K_phi", "Kp", "Kd", "settle time (2% band) [s]",
         "peak wheel speed [m/s]", "limit [m/s]"], rows,
        caption=f"{name}, simulated up to the first event ({horizon:.0f} s)"))
    return rows, panel(*parts, *figures)


controls = {
    "name": widgets.Dropdown(options=ec.builtin_names(), value="paper-fig4",
                             description="scenario"),
    "max_wheel_speed": widgets.FloatSlider(value=0.3, min=0.05, max=0.6, step=0.01,
                                           description="wheel limit", continuous_update=False),
}

# %%
if QUICK:
    rows, page = compare("paper-fig4", 0.3)
    display(HTML(page))
else:
    display(widgets.VBox(list(controls.values())))
    handle = display(HTML(compare(**{k: w.value for k, w in controls.items()})[1]),
                     display_id=True)

    def on_change(change):
        handle.update(HTML(compare(**{k: w.value for k, w in controls.items()})[1]))

    for w in controls.values():
        w.observe(on_change, "value")
