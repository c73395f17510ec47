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
# Pick a **scenario** (a team of `n` robots built from the sliders, a built-in scenario
# with its own robots and events, or your own scenario file: choose "scenario file" and
# type its path), a **version** of the planner (Eq. (3), (4) or (5)-(6)), then move the
# sliders: the radius `R`, the planner gains `K_rho`, `K_phi`, `Omega` (Version 1;
# Version 3 uses it as every robot's forcing term, so the agreed speed is `Omega`), `s`
# (Version 2), `K_Omega` (Version 3), the DFL gains `Kp`, `Kd`, `xi_min`, the control
# period `dt` and a noise level. Choosing a scenario sets the sliders from its gains.
# Each release re-runs the simulation with ideal localization and redraws the panel:
#
# * the trajectories, the Fig. 5 quantities against their expected values, the wheel
#   speeds against the limit, and the eigenvalues of the error dynamics at the team's
#   largest size with the Euler stability disc at `dt` and whether the phase order is
#   kept; the steady-state table; "full figures" adds the snapshot trajectories and the
#   detailed eigenvalue map (slower);
# * with a noise level > 0: the amplification of noise on the broadcast phases by the
#   implemented planner against the L2 gain (the simulated run itself has no noise source
#   with ideal localization; see `analysis/tuning.py`).
#
# With **laser** localization the ideal run is shown at once and replaced by the laser
# run (laser, detector, mutual localization in the loop) when it is done; the bar shows
# its progress, and a new slider move cancels it. **Export gains** writes the gains file
# named beside it, which `encircle simulate SCENARIO --gains FILE` applies; **Start from
# design** sets the sliders from such a file, e.g. one written by
# `encircle design paper-fig4 --out gains.json`. A refused file or value is one line in
# the status line.
#
# Everything here is in tested modules: `analysis.tuning`,
# `analysis.notebook_support.tuning_app` (the widgets), `analysis.studies`. With
# `ENCIRCLE_NOTEBOOK_QUICK=1` the notebook moves the sliders itself (two fixed updates,
# a gains file exported and read back) and does not wait for you (this is how the tests
# run it).

# %%
import tempfile
from pathlib import Path

from IPython.display import HTML, display

from analysis.notebook_support import quick_mode
from analysis.notebook_support.tuning_app import TuningApp

QUICK = quick_mode()

# %% [markdown]
# The panel below the sliders is redrawn in place after every release.

# %%
if QUICK:
    # Headless: nothing moves the widgets, so the notebook does, as a user would: a team
    # of 3 from the sliders (Version 1, with a noise level), then paper-fig4 driven by
    # Version 2, its gains exported and read back.
    app = TuningApp(n=3, duration=60.0, noise=0.01)
    first = app.result
    display(HTML(app.html))
    app.set(scenario="paper-fig4", version=2, s=12.0, K_phi=0.2, duration=80.0, noise=0.0)
    second = app.result
    display(HTML(app.html))
    app.gains_file.value = str(Path(tempfile.mkdtemp(prefix="encircle-tune-")) / "gains.json")
    app.export_gains()
    print(app.message)
    app.start_from_design()
    print(app.message)
    print(f"quick mode: {first.run.scenario.duration:.0f} s and "
          f"{second.run.scenario.duration:.0f} s runs")
    app.close()
else:
    app = TuningApp()
    display(app.widget)
