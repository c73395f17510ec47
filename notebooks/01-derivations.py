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
# # 01 · Derivations: the polar model, the flatness map, the DFL
#
# Everything below is derived by sympy in `proofs/kinematics.py` and `proofs/dfl.py` from
# the Cartesian unicycle `x' = v cos(theta)`, `y' = v sin(theta)`, `theta' = omega` with
# `rho = |(x, y)|`, `phi = atan2(y, x)` and `gamma = phi + pi - theta` (Fig. 2 of the
# paper); this notebook only shows the results as equations.

# %%
import matplotlib.pyplot as plt
import sympy as sp
from IPython.display import HTML, Image, Math, display

from analysis.notebook_support import figure_png, html_table
from analysis.notebook_support.derivations import gamma_rate_check, polar_model_comparison
from proofs import dfl, kinematics

# %% [markdown]
# ## The polar model (Sec. 4, after Aicardi et al.)
#
# The paper's right-hand sides beside the derived ones:

# %%
rows = polar_model_comparison()
for r in rows:
    mark = r"\quad\checkmark" if r["agree"] else r"\quad\text{(differs)}"
    display(Math(rf"\text{{paper: }}{r['lhs']} = {r['paper']}\qquad"
                 rf"\text{{derived: }}{r['lhs']} = {r['ours']}{mark}"))
display(HTML(html_table(["equation", "paper", "derived", "agree"],
                        [(r["name"], r["paper"], r["ours"], r["agree"]) for r in rows])))

# %% [markdown]
# The paper prints `gamma' = sin(gamma)/rho - omega`; the derivation gives
# `v sin(gamma)/rho - omega` (the two agree only for `v = 1`). Along an exact unicycle arc
# (`v = 0.2 m/s`, `omega = 0.5 rad/s`) the numerical derivative of `gamma` follows the
# derived formula:

# %%
c = gamma_rate_check(v=0.2, omega=0.5)
fig, ax = plt.subplots(figsize=(8, 3.2))
ax.plot(c["t"], c["numeric"], lw=3, alpha=0.4, label="d gamma/dt (finite differences)")
ax.plot(c["t"], c["ours"], "--", label="v sin(gamma)/rho - omega (derived)")
ax.plot(c["t"], c["paper"], ":", label="sin(gamma)/rho - omega (printed)")
ax.set_xlabel("t [s]")
ax.set_ylabel("gamma' [rad/s]")
ax.legend(fontsize=8)
ax.grid(alpha=0.3)
display(Image(data=figure_png(fig)))

# %% [markdown]
# ## The flatness map
#
# `(rho, phi)` are flat outputs: from them and two derivatives (`r0, r1, r2` for `rho`,
# `p0, p1, p2` for `phi`) the state and the inputs follow, for forward motion `v > 0`:

# %%
fm = kinematics.flat_map_symbolic()
names = {"v": "v", "gamma": r"\gamma", "omega": r"\omega", "theta": r"\theta"}
for key, lhs in names.items():
    display(Math(rf"{lhs} = {sp.latex(fm[key])}"))
res = kinematics.check_flat_map()
display(HTML(html_table(["residual of", "simplifies to"], res.items(),
                        caption="the map substituted back into the polar model")))

# %% [markdown]
# On the circle `rho = R`, `phi' = Omega` (the regular formation):

# %%
for key, e in kinematics.steady_state_flat().items():
    display(Math(rf"{names.get(key, key)} = {sp.latex(e)}"))

# %% [markdown]
# ## Dynamic feedback linearization (Oriolo, De Luca, Vendittelli 2002)
#
# Extended unicycle with `xi = v`, `xi' = a`. Cartesian output `y = (x, y)`:
# `y'' = A (a, omega)` and the law `(a, omega) = A^{-1} u`:

# %%
cart = dfl.cartesian_decoupling()
display(Math(r"A = " + sp.latex(cart["A"]) + r",\qquad \det A = " + sp.latex(cart["det"])))
display(Math(r"\begin{pmatrix}a\\ \omega\end{pmatrix} = " + sp.latex(cart["law"])))
display(Math(r"A\,(a, \omega)^T - u = " + sp.latex(cart["residual"])))

# %% [markdown]
# The same in polar outputs `(rho, phi)`: `(rho'', phi'') = f + A_p (a, omega)`, singular
# where `xi = 0`, as the Cartesian one:

# %%
pol = dfl.polar_decoupling()
display(Math(r"f = " + sp.latex(pol["f"]) + r",\qquad A_p = " + sp.latex(pol["A"])))
display(Math(r"\det A_p = " + sp.latex(pol["det"])))
