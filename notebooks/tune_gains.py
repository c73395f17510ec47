# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Tuning the gains of `paper-fig4`
#
# Sliders for the planner gains (K_rho, K_phi, Omega; Eqs. (2)-(3)), the DFL tracker
# gains (Kp, Kd) and the run's duration. Releasing a slider re-runs the simulation (ideal
# localization, about 11 s for the full 700 s) and shows the trajectories, the Fig. 5
# panels and the steady-state table (our mean and worst relative error in each 30 s
# window before an event and at the end, next to the paper's formula).
#
# Everything here calls tested code: `encircle_core.sim` for the scenario and the run,
# `analysis.plots` for the figures, `analysis.report.paper_figures` for the table.
# With `ENCIRCLE_NOTEBOOK_QUICK=1` the notebook runs one short simulation with the
# default gains and does not wait for the sliders (this is how the tests run it).

# %%
import os
import tempfile
from pathlib import Path

import ipywidgets as widgets
from IPython.display import Image, display

from analysis.plots import plot_fig5, plot_trajectories
from analysis.report.paper_figures import steady_state_table
from encircle_core.errors import ConfigError
from encircle_core.sim.runfile import run_json
from encircle_core.sim.scenario import load_scenario, scenario_from_dict
from encircle_core.sim.simulate import simulate

QUICK = os.environ.get("ENCIRCLE_NOTEBOOK_QUICK") == "1"
BASE = load_scenario("paper-fig4")
OUT = Path(tempfile.mkdtemp(prefix="encircle-tune-"))


# %%
def with_gains(K_rho, K_phi, Omega, Kp, Kd):
    """``paper-fig4`` with the given gains, validated like a scenario file."""
    data = BASE.model_dump()
    data["planner"].update(K_rho=float(K_rho), K_phi=float(K_phi), Omega=float(Omega))
    data["tracker"].update(Kp=float(Kp), Kd=float(Kd))
    return scenario_from_dict(data, origin="sliders")


def run_and_show(K_rho, K_phi, Omega, Kp, Kd, duration):
    """Simulate, print the steady-state table, show the trajectories and Fig. 5."""
    try:
        run = simulate(with_gains(K_rho, K_phi, Omega, Kp, Kd), duration=float(duration),
                       localization="ideal")
    except ConfigError as exc:
        print(f"not run: {exc}")
        return None
    info = run_json(run)
    windows = run.metrics["windows"]
    print(f"K_rho={K_rho:g} K_phi={K_phi:g} Omega={Omega:g} Kp={Kp:g} Kd={Kd:g}, "
          f"{info['duration']:.0f} s")
    for w in windows:
        print(f"  t {w['start']:.0f}-{w['end']:.0f} s, n={w['n']}, "
              f"|rho-R|/R<={w['target_distance_max_rel_err']:.2%}, "
              f"speed err<={w['angular_speed_max_rel_err']:.2%}")
    if windows:
        print(steady_state_table(run.arrays, windows, run.scenario.planner.R, Omega))
    else:
        print("no steady-state window: the run is shorter than one 30 s window")
    display(Image(filename=str(plot_trajectories(run.arrays, info, OUT / "traj.png"))))
    display(Image(filename=str(plot_fig5(run.arrays, info, OUT / "fig5.png"))))
    return run


# %%
p, tr = BASE.planner, BASE.tracker
style = {"description_width": "70px"}
layout = widgets.Layout(width="420px")


def slider(name, value, lo, hi, step):
    return widgets.FloatSlider(value=value, min=lo, max=hi, step=step, description=name,
                               continuous_update=False, readout_format=".3g",
                               style=style, layout=layout)


controls = {
    "K_rho": slider("K_rho", p.K_rho, 0.01, 1.0, 0.01),
    "K_phi": slider("K_phi", p.K_phi, 0.01, 1.0, 0.01),
    "Omega": slider("Omega", p.Omega, 0.01, 0.3, 0.005),
    "Kp": slider("Kp", tr.Kp, 0.1, 5.0, 0.1),
    "Kd": slider("Kd", tr.Kd, 0.1, 5.0, 0.1),
    "duration": slider("duration", 60.0 if QUICK else BASE.duration, 30.0, 1000.0, 10.0),
}

# %%
if QUICK:
    # Headless: the widgets exist, but nothing moves them; one run with the defaults.
    run = run_and_show(**{k: w.value for k, w in controls.items()})
else:
    display(widgets.VBox(list(controls.values())),
            widgets.interactive_output(run_and_show, controls))
