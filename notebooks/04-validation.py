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
# # 04 · Theory against the full simulation
#
# The full simulation with the **laser** in the loop: every robot scans, detects anonymous
# markers, registers and tracks its neighbours and the target with a multi-EKF, and steers
# from its own estimate (`encircle_core/sim/agent.py`). Against it, three predictions:
#
# 1. **decay**: after each event the phase error decays at the slowest mode's rate,
#    `K_phi (1 - cos(2 pi/n))` for Versions 1-2 (Props. 1-2; `-log|1 + dt lambda|/dt` for
#    the Euler planner at `dt`), measured by a fit of `log |e_phi|`, on the planners'
#    reference phases and on the robots' true phases;
# 2. **steady state**: distance `2 R sin(pi/n)` between neighbours, `R` to the target,
#    angular speed `Omega` (Fig. 5), against the last 30 s before each event;
# 3. **noise**: the L2 gain from noise on the broadcast phases to the phase error
#    (`proofs/lyapunov/l2gain.py`, a bound) against the amplification measured on the
#    implemented planner.
#
# The measurements are in `analysis/studies/validation.py` (tested). Quick mode: three
# robots of `paper-fig4` for 30 s (the robots are not yet on the circle then); the full
# mode runs the whole `paper-fig4` (about 3 minutes).

# %%
import tempfile
from pathlib import Path

import numpy as np
from IPython.display import HTML, Image, display

import encircle_core as ec
from analysis import plot_run
from analysis.notebook_support import figure_png, html_table, quick_mode
from analysis.notebook_support.figures import decay_figure
from analysis.studies.validation import decay_fits, noise_amplification, phase_error_norm
from analysis.tuning import steady_state_rows

QUICK = quick_mode()
base = ec.load_scenario("paper-fig4")
three = [r for r in base.model_dump()["robots"] if r["active"]]
scenario = base.replace(events=[], robots=three, duration=30.0) if QUICK else base
run = ec.simulate(scenario, localization="laser", seed=0)
print(f"{run.localization} localization, {run.scenario.duration:.0f} s, "
      f"events: {[(e['time'], e['kind'], e['robot']) for e in run.events]}")

# %% [markdown]
# ## 1. Decay of the phase error after each event

# %%
fits = {src: decay_fits(run, src) for src in ("ref", "pose")}
rows = []
for src, label in (("ref", "reference phases"), ("pose", "robots' phases")):
    for f in fits[src]:
        rows.append((label, f"{f['start']:.0f}-{f['end']:.0f} s", f["n"],
                     f["predicted_continuous"], f["predicted_sampled"], f["measured"],
                     None if f["measured"] is None
                     else f["measured"] / f["predicted_sampled"] - 1))
display(HTML(html_table(
    ["phases", "stretch", "n", "predicted (continuous) [1/s]", "predicted (Euler at dt) [1/s]",
     "measured [1/s]", "measured / predicted - 1"], rows,
    caption="slowest-mode decay rate: predicted against the fitted one")))
t = run.arrays["t"]
errors = {"ref": phase_error_norm(run, "ref"), "pose": phase_error_norm(run, "pose")}
display(Image(data=figure_png(decay_figure(t, errors, fits,
                                           [e["time"] for e in run.events]))))

# %% [markdown]
# The reference phases are the planners' own state: once started (at each robot's first
# estimate) they depend only on the broadcast phases, so they follow the prediction
# closely. The robots' phases add the tracking error of the DFL, which the laser's
# estimation noise keeps from falling below a floor.
#
# ## 2. Steady state

# %%
ss = steady_state_rows(run)
if ss:
    display(HTML(html_table(
        ["window", "n", "quantity", "predicted", "measured (mean)", "measured: max rel. error"],
        ss, caption="Fig. 5 quantities in the last 30 s before each event and at the end")))
else:
    print("no steady-state window in this run")
out = Path(tempfile.mkdtemp(prefix="encircle-validation-"))
for path in plot_run(run, out):
    display(Image(filename=str(path)))

# %% [markdown]
# ## 3. Noise on the broadcast phases: the L2 gain against the measured amplification

# %%
rng = np.random.default_rng(0)
noise_rows = []
for n in (3, 4) if QUICK else (2, 3, 4, 5, 6):
    nz = noise_amplification(scenario, n, 0.01, rng, horizon=150.0 if QUICK else 600.0,
                             gain_method="brl")
    noise_rows.append((n, nz["gain"], nz["peak_frequency"], nz["worst"], nz["white"],
                       nz["worst"] / nz["gain"]))
display(HTML(html_table(
    ["n", "L2 gain (bounded-real lemma)", "peak frequency [rad/s]",
     "measured: worst-case sinusoid", "measured: white noise", "worst / L2 gain"],
    noise_rows, caption="||e_phi||_2 / ||w||_2 of the implemented planner, 0.01 rad noise")))
