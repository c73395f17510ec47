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
# # 02 · Circulant spectra and Propositions 1-3
#
# The phase errors `e = phi_bar - phi` of the Appendix obey `e' = A e` with
# `A = K_phi (C - I)` (Version 1), `K_phi (C - I) + D/s` (Version 2) and the block matrix
# `[[0, K_Omega I], [C - I, K_phi (C - I)]]` on `(e_Omega, e_phi)` (Version 3). `C` and `D`
# are circulant, so the DFT vectors diagonalize them: on frequency `k`, `C - I` is
# `cos(2 pi k/n) - 1` and `D` is `i sin(2 pi k/n)` (`proofs/circulant.py`).
#
# The map below follows `n`, the version and the gains (sliders; in quick mode a fixed
# set). It marks
#
# * the **sampled-data** stability at the control period `dt`: the planner steps the
#   phases by explicit Euler, so each eigenvalue `lambda` must lie in the disc
#   `|1 + dt lambda| < 1` (`proofs/lyapunov/sampled.py`);
# * whether the **order** of the robots is kept for every start: always for Version 1,
#   iff `K_phi s >= 1` for Version 2 (`n >= 3`), iff `K_Omega / K_phi^2 <= r*(n)` for
#   Version 3 with equal forcing terms (claims `order-v1/v2/v3`).

# %%
import ipywidgets as widgets
import sympy as sp
from IPython.display import HTML, Math, display

from analysis.notebook_support import figure_png, html_table, panel, quick_mode
from analysis.notebook_support.figures import eigen_map_figure, region_figure
from analysis.studies.spectra import spectrum_map
from proofs import circulant
from proofs.lyapunov.ring import Gains
from proofs.registry import run_claims

QUICK = quick_mode()

# %% [markdown]
# ## The closed forms (Propositions 1-3)

# %%
m, n = circulant.m_sym, circulant.n_sym
display(Math(r"\text{Prop. 1: }\lambda_m = " + sp.latex(circulant.eig_prop1())))
display(Math(r"\text{Prop. 2: }\lambda_m = " + sp.latex(circulant.eig_prop2())
             + r",\quad f = 1/s"))
lam3 = circulant.eig_prop3()
display(Math(r"\text{Prop. 3: }\lambda_m = " + sp.latex(lam3[0]) + r",\ "
             + sp.latex(lam3[1])))
proof = circulant.prove_dft_general_n()
exact = {k: all(circulant.cyclotomic_check(k).values()) for k in range(1, 9)}
display(HTML(html_table(
    ["check", "result"],
    [("DFT vectors are eigenvectors of C and D, general n (sympy residuals)",
      ", ".join(f"{k}: {v}" for k, v in proof.items())),
     ("exact check in Q(w), n = 1..8 (cyclotomic arithmetic)", all(exact.values()))])))
ids = ["prop1", "prop3", "prop3-eigen-relation", "prop3-smallest-eigenvalue"]
if not QUICK:
    ids.insert(1, "prop2")
recs = run_claims(ids)
display(HTML(html_table(["claim", "statement", "verdict", "condition"],
                        [(r["id"], r["statement"], r["verdict"], r.get("condition"))
                         for r in recs])))


# %% [markdown]
# ## The eigenvalue map

# %%
def map_panel(version, n, K_phi, s, K_Omega, dt):
    """Eigenvalues, per-mode rates and the gain-plane regions at one point (HTML)."""
    g = Gains(K_phi=K_phi, s=s, K_Omega=K_Omega)
    spec = spectrum_map(version, n, g, dt)
    table = html_table(
        ["version", "n", "slowest rate (continuous) [1/s]", "slowest rate at dt [1/s]",
         "sampled-data stable", "K_phi dt", "stable K_phi dt interval", "order kept"],
        [(f"Version {version}", n, spec.exact_rate, spec.sampled_rate, spec.sampled_stable,
          spec.a, f"({spec.a_min:.4g}, {spec.a_max:.4g})", spec.order_kept)])
    return panel(table, figure_png(eigen_map_figure(spec)),
                 figure_png(region_figure(version, n, g, dt, points=30 if QUICK else 80)))


controls = {
    "version": widgets.Dropdown(options=[1, 2, 3], value=1, description="version"),
    "n": widgets.IntSlider(value=6, min=2, max=40, description="n", continuous_update=False),
    "K_phi": widgets.FloatLogSlider(value=0.5, base=10, min=-2, max=1.5, description="K_phi",
                                    continuous_update=False),
    "s": widgets.FloatLogSlider(value=4.0, base=10, min=-1, max=2, description="s",
                                continuous_update=False),
    "K_Omega": widgets.FloatLogSlider(value=0.1, base=10, min=-3, max=1,
                                      description="K_Omega", continuous_update=False),
    "dt": widgets.FloatLogSlider(value=0.05, base=10, min=-3, max=0.5, description="dt",
                                 continuous_update=False),
}

# %%
if QUICK:
    # a fixed set: each version once, one of them outside its order/stability region
    for point in ({"version": 1, "n": 6, "K_phi": 0.5, "s": 4.0, "K_Omega": 0.1, "dt": 0.05},
                  {"version": 2, "n": 5, "K_phi": 0.1, "s": 4.0, "K_Omega": 0.1, "dt": 0.05},
                  {"version": 3, "n": 4, "K_phi": 1.0, "s": 4.0, "K_Omega": 0.25, "dt": 1.2}):
        display(HTML(map_panel(**point)))
else:
    display(widgets.VBox(list(controls.values())))
    handle = display(HTML(map_panel(**{k: w.value for k, w in controls.items()})),
                     display_id=True)

    def on_change(change):
        handle.update(HTML(map_panel(**{k: w.value for k, w in controls.items()})))

    for w in controls.values():
        w.observe(on_change, "value")
