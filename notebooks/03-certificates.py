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
# # 03 · Lyapunov certificates
#
# A certificate for the Appendix error dynamics `e' = A e` on `1'e = 0` is a matrix
# `P > 0` and a rate `alpha` with `A'P + PA + 2 alpha P <= 0` there: then `e'Pe` decays at
# least like `exp(-2 alpha t)`. Three ways to find one (`proofs/lyapunov/`):
#
# * **full**: one SDP on the `(n - 1)`-dimensional restriction (grows as `n^3`);
# * **reduced**: the ring's symmetry makes `A` block diagonal per frequency, one small
#   block each;
# * **all-n**: one polynomial family `Q(sigma)` over the mode parameter
#   `sigma = sqrt(1 - cos(2 pi k/n))`, computed once, valid for every `n`.
#
# Each certificate is re-checked without its solver (numpy eigenvalues on a basis of
# `1'e = 0` built separately, or per block against an FFT of the ring); the rates are
# compared with the exact spectral rate `-max Re lambda`. Quick mode keeps `n` small.

# %%
from IPython.display import HTML, Image, display

from analysis.notebook_support import figure_png, html_table, quick_mode
from analysis.notebook_support.figures import scaling_figure
from analysis.studies.certificates import certificate_rows
from proofs.lyapunov.ring import Gains

QUICK = quick_mode()
GAINS = Gains(K_phi=1.0, Omega=0.06, s=10.0, K_Omega=0.25)
NS = [3, 5, 10, 30] if QUICK else [3, 5, 8, 12, 30, 100, 300, 1000, 3000]
FULL_MAX = 10 if QUICK else 12  # the full SDP of Version 3 at n = 20 takes ~40 s
VERSIONS = [1, 3] if QUICK else [1, 2, 3]

results = {v: certificate_rows(v, NS, GAINS, full_max_n=FULL_MAX) for v in VERSIONS}

# %%
for version, out in results.items():
    rows = [(r["method"], r["n"], r["alpha"], r["exact"], r["ratio"], r["seconds"],
             r["checked"]) for r in out["rows"]]
    display(HTML(html_table(
        ["method", "n", "certified alpha [1/s]", "exact rate [1/s]", "alpha / exact",
         "seconds", "re-checked"], rows,
        caption=f"Version {version}, gains {GAINS.as_dict()}; all-n family computed once "
                f"in {out['family_seconds']:.2f} s")))
    display(Image(data=figure_png(scaling_figure(out["rows"]))))

# %% [markdown]
# The full method's time grows fastest with `n`; the reduced one solves one small block
# per frequency; the all-n family costs one computation and then only its instantiation.
# Its certified rate is a lower bound valid for every `n` at once, so it may sit below the
# exact rate of a particular `n`.
