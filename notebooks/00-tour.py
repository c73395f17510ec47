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
# # 00 · A tour of encircle
#
# **The paper.** Franchi, Stegagno, Di Rocco and Oriolo, *Distributed Target Localization
# and Encirclement with a Multi-Robot System* (IFAC 2010). Unicycle robots with anonymous
# laser detections and limited radios localize each other and a target, and encircle it:
# each robot runs an *exosystem* that plans its reference radius (Eq. (2), `rho^r -> R`)
# and phase (Version 1, Eq. (3): a given angular speed `Omega`; Version 2, Eq. (4): an
# escape window `s`; Version 3, Eqs. (5)-(6): the robots agree on the speed), and a
# dynamic-feedback-linearization tracker follows it. Propositions 1-3 claim exponential
# convergence to the regular formation (distance `2 R sin(pi/n)` between neighbours), the
# Appendix proves them with circulant matrices, and Section 5 states sensing conditions.
#
# **What the suite found.** Every statement is a claim in `proofs/claims/`, checked by
# computation (sympy, exact arithmetic, SDP certificates, simulation); the verdict is what
# the computation concludes: `proved` (every n, machine-checked), `confirmed` (every case
# tried), `conditional` (true exactly under a stated condition), `refuted` (false as
# stated, with a counterexample you can re-run), `open`. Every claim of `encircle verify` is
# listed, the simulator's included; in full mode all of them run (records of unchanged code
# come from the same cache as `encircle verify`), in quick mode only a handful of fast
# claims, and the table names every claim it did not run as not run.

# %%
from IPython.display import HTML, Image, display

from analysis.notebook_support import figure_png, html_table, quick_mode
from analysis.notebook_support.tour import claim_rows, not_run, run_tour_claims, verdict_counts

QUICK = quick_mode()
records = run_tour_claims(QUICK)
counts = verdict_counts(records)
skipped = not_run(records)
display(HTML(html_table(["verdict", "claims"], [*counts.items(), ("not run", len(skipped))],
                        caption=f"verdicts of the {len(records) - len(skipped)} of "
                                f"{len(records)} claims run in this notebook")))
if skipped:
    print(f"not run here ({len(skipped)}): {', '.join(skipped)}")

# %%
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(figsize=(6, 2.6))
colors = {"proved": "C2", "confirmed": "C0", "conditional": "C1", "refuted": "C3",
          "open": "0.5"}
ax.barh(list(counts), list(counts.values()), color=[colors[v] for v in counts])
ax.set_xlabel("claims")
ax.set_title("what the computations concluded")
ax.invert_yaxis()
display(Image(data=figure_png(fig)))

# %% [markdown]
# The claims one by one (statement as the paper makes it; for `conditional` verdicts the
# exact condition found):

# %%
display(HTML(html_table(["id", "where in the paper", "statement", "verdict", "condition"],
                        claim_rows(records))))

# %% [markdown]
# A few findings to start with: the polar model as printed misses `v` in `gamma'`
# (`kinematics-polar`, see notebook 01); the matrix `D` of the Appendix has the wrong sign
# (`appendix-circulant-definitions`); Version 2 keeps the robots' order only when
# `K_phi s >= 1` (`order-v2`, notebook 02); Version 3 does not keep it in general
# (`order-v3`).
#
# **How to run everything.**
#
# | what | command |
# |---|---|
# | every check and the test suite | `make test` |
# | the report | `make report` (`encircle report --quick`: a fast one) |
# | the claims table | `encircle verify --json claims.json` |
# | a simulation | `encircle simulate paper-fig4 --out runs/fig4 --plot` |
# | these notebooks | `make notebooks` (JupyterLab on `notebooks/`) |
#
# The notebooks: 01 derivations (sympy), 02 spectra and Propositions 1-3, 03 Lyapunov
# certificates, 04 theory against the full simulation, 05 live gain tuning, 06 gain design
# with casadi.
