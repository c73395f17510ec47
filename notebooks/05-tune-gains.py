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
# # 05 · Tuning the gains live
#
# Pick a **scenario** (a team of `n` robots built from the sliders, or any built-in
# scenario with its own robots and events) and a **version** of the planner (Eq. (3),
# (4) or (5)-(6)), then move the sliders: the radius `R`, the planner gains `K_rho`,
# `K_phi`, `Omega` (Version 1; Version 3 uses it as every robot's forcing term, so the
# agreed speed is `Omega`), `s` (Version 2), `K_Omega` (Version 3), the DFL gains `Kp`,
# `Kd`, the control period `dt` and a noise level. Each release re-runs the simulation
# (ideal localization) and shows
#
# * the trajectories and the Fig. 5 panels, with the steady-state table;
# * the eigenvalue map of the error dynamics at the team's largest size, with the Euler
#   stability disc at `dt` and whether the phase order is kept;
# * the peak wheel speed against the robot's limit;
# * with a noise level > 0: the amplification of noise on the broadcast phases by the
#   implemented planner against the L2 gain (the simulated run itself has no noise source
#   with ideal localization; see `analysis/tuning.py`).
#
# Everything computed here is in tested modules: `analysis.tuning` (`scenario_from_sliders`,
# `tune_update`), `analysis.studies`, `analysis.notebook_support`. With
# `ENCIRCLE_NOTEBOOK_QUICK=1` the notebook runs two fixed updates and does not wait for
# the sliders (this is how the tests run it).

# %%
import html
import tempfile
from pathlib import Path

import ipywidgets as widgets
from IPython.display import HTML, display

import encircle_core as ec
from analysis import plot_run
from analysis.notebook_support import figure_png, html_table, panel, quick_mode
from analysis.notebook_support.figures import eigen_map_figure, wheel_figure
from analysis.tuning import DEFAULTS, scenario_from_sliders, tune_update, wheel_speeds

QUICK = quick_mode()
OUT = Path(tempfile.mkdtemp(prefix="encircle-tune-"))
SLIDERS = "team from the sliders"


# %%
def update_panel(scenario, version, n, R, K_rho, K_phi, Omega, s, K_Omega, Kp, Kd, dt,
                 noise, duration):
    """Build the scenario, run one update; returns it and its HTML panel."""
    try:
        base = None if scenario == SLIDERS else ec.load_scenario(scenario)
        sc = scenario_from_sliders(version, None if base else n, R, K_rho, K_phi, Omega, s,
                                   K_Omega, Kp, Kd, dt, duration=duration, base=base)
        res = tune_update(sc, noise=noise)
    except ec.ConfigError as exc:
        return None, panel(f"<p><b>not run:</b> {html.escape(str(exc))}</p>")
    run = res.run
    parts = [f"<h3>{run.scenario.name}: Version {version}, "
             f"{run.scenario.duration:.0f} s, dt = {run.scenario.dt:g} s</h3>"]
    if res.rows:
        parts.append(html_table(
            ["window", "n", "quantity", "expected", "ours (mean)", "ours: max rel. error"],
            res.rows, caption="steady state (last 30 s before each event and at the end)"))
    else:
        parts.append("<p>no steady-state window: no stretch of 30 s between events</p>")
    wheel = "AT THE LIMIT" if res.saturated_fraction > 0 else "within the limit"
    parts.append(f"<p>peak wheel speed {res.peak_wheel_speed:.3f} m/s, limit "
                 f"{res.wheel_limit:.3f} m/s: {wheel} "
                 f"({100 * res.saturated_fraction:.2f}% of the robot-samples saturated)</p>")
    if res.noise is not None:
        nz = res.noise
        parts.append(html_table(
            ["n", "noise [rad]", "L2 gain", "measured: worst-case sinusoid",
             "measured: white noise", "rms phase error (white)", "bound gain x rms(w)"],
            [[nz["n"], nz["noise"], nz["gain"], nz["worst"], nz["white"],
              nz["rms_error_white"], nz["rms_bound_white"]]],
            caption="noise on the broadcast phases: implemented planner vs L2 gain"))
    parts += plot_run(run, OUT / run.scenario.name)
    parts.append(figure_png(wheel_figure(run.arrays["t"], wheel_speeds(run), res.wheel_limit)))
    if res.spectrum is not None:
        parts.append(figure_png(eigen_map_figure(res.spectrum)))
    return res, panel(*parts)


# %%
style = {"description_width": "80px"}
layout = widgets.Layout(width="420px")


def slider(name, value, lo, hi, step, kind=widgets.FloatSlider):
    return kind(value=value, min=lo, max=hi, step=step, description=name,
                continuous_update=False, style=style, layout=layout)


controls = {
    "scenario": widgets.Dropdown(options=[SLIDERS, *ec.builtin_names()], value=SLIDERS,
                                 description="scenario", style=style, layout=layout),
    "version": widgets.Dropdown(options=[1, 2, 3], value=DEFAULTS["version"],
                                description="version", style=style, layout=layout),
    "n": slider("n", DEFAULTS["n"], 2, 10, 1, widgets.IntSlider),
    "R": slider("R [m]", DEFAULTS["R"], 0.2, 2.0, 0.05),
    "K_rho": slider("K_rho", DEFAULTS["K_rho"], 0.01, 1.0, 0.01),
    "K_phi": slider("K_phi", DEFAULTS["K_phi"], 0.01, 2.0, 0.01),
    "Omega": slider("Omega", DEFAULTS["Omega"], -0.3, 0.3, 0.005),
    "s": slider("s [s]", DEFAULTS["s"], 1.0, 60.0, 0.5),
    "K_Omega": slider("K_Omega", DEFAULTS["K_Omega"], 0.0005, 0.2, 0.0005),
    "Kp": slider("Kp", DEFAULTS["Kp"], 0.1, 5.0, 0.1),
    "Kd": slider("Kd", DEFAULTS["Kd"], 0.1, 5.0, 0.1),
    "dt": slider("dt [s]", DEFAULTS["dt"], 0.01, 0.5, 0.01),
    "noise": slider("noise [rad]", 0.0, 0.0, 0.1, 0.005),
    "duration": slider("duration", 200.0, 30.0, 1000.0, 10.0),
}
controls["K_Omega"].readout_format = ".4f"

# %% [markdown]
# The panel below is replaced in place after every slider release (and is what a
# headless run records).

# %%
values = {k: w.value for k, w in controls.items()}
if QUICK:
    # Headless: the widgets exist but nothing moves them. Two fixed updates: a team of 3
    # from the sliders (Version 1, with a noise level), and paper-fig4 driven by Version 2.
    first, page = update_panel(**{**values, "n": 3, "duration": 60.0, "noise": 0.01})
    display(HTML(page))
    second, page = update_panel(**{**values, "scenario": "paper-fig4", "version": 2,
                                   "s": 12.0, "K_phi": 0.2, "duration": 80.0})
    display(HTML(page))
    print(f"quick mode: {first.run.scenario.duration:.0f} s and "
          f"{second.run.scenario.duration:.0f} s runs")
else:
    display(widgets.VBox(list(controls.values())))
    handle = display(HTML(update_panel(**values)[1]), display_id=True)

    def on_change(change):
        handle.update(HTML(update_panel(**{k: w.value for k, w in controls.items()})[1]))

    for w in controls.values():
        w.observe(on_change, "value")
