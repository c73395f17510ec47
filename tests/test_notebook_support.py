"""Helpers of analysis.notebook_support: tables, quick mode, derivations, figures."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.notebook_support import figure_png, html_table, quick_mode
from analysis.notebook_support.derivations import gamma_rate_check, polar_model_comparison


def test_html_table_escapes_and_formats() -> None:
    out = html_table(["a", "b<c"], [["p1**2*r0**2", 1.23456789e-9], [True, None]])
    assert "<th>b&lt;c</th>" in out and "<td>p1**2*r0**2</td>" in out
    assert "<td>1.235e-09</td>" in out and "<td>yes</td>" in out and "\u2014" in out
    with pytest.raises(ValueError, match="2 columns"):
        html_table(["a", "b"], [[1]])


def test_quick_mode_reads_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ENCIRCLE_NOTEBOOK_QUICK", "1")
    assert quick_mode()
    monkeypatch.setenv("ENCIRCLE_NOTEBOOK_QUICK", "0")
    assert not quick_mode()


@pytest.mark.slow
def test_polar_model_differs_from_the_paper_only_in_gamma() -> None:
    rows = {r["name"]: r for r in polar_model_comparison()}
    assert [rows[k]["agree"] for k in ("rho_dot", "gamma_dot", "phi_dot")] == [True, False, True]
    assert "v" in rows["gamma_dot"]["ours"] and "v" not in rows["gamma_dot"]["paper"]


def test_gamma_rate_follows_the_derived_formula_not_the_printed_one() -> None:
    c = gamma_rate_check(v=0.2, omega=0.5)
    assert np.max(np.abs(c["numeric"] - c["ours"])) < 1e-5
    assert np.max(np.abs(c["numeric"] - c["paper"])) > 0.1
    one = gamma_rate_check(v=1.0, omega=0.5)  # v = 1: the misprint is invisible
    assert np.max(np.abs(one["ours"] - one["paper"])) < 1e-12


@pytest.mark.slow
def test_figures_render_to_png() -> None:
    import matplotlib.pyplot as plt

    from analysis.notebook_support.figures import eigen_map_figure, region_figure
    from analysis.studies.spectra import spectrum_map
    from proofs.lyapunov.ring import Gains

    g = Gains(K_phi=0.3, s=5.0, K_Omega=0.02)
    figs = [eigen_map_figure(spectrum_map(v, 5, g, 0.05)) for v in (1, 2, 3)]
    figs += [region_figure(v, 5, g, 0.05, points=12) for v in (1, 2)]
    for fig in figs:
        png = figure_png(fig)
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert not plt.get_fignums()


@pytest.mark.slow
def test_tour_runs_the_quick_claims_and_lists_the_others() -> None:
    from analysis.commands.verify import SIM_CLAIMS
    from analysis.notebook_support.tour import (
        QUICK_CLAIMS,
        claim_rows,
        not_run,
        run_tour_claims,
        verdict_counts,
    )
    from proofs.registry import all_claims

    records = run_tour_claims(quick=True)
    every = [c.id for c in all_claims(SIM_CLAIMS)]
    assert [r["id"] for r in records] == every  # the simulator's claims listed too
    assert len(every) > len(all_claims())
    ran = [r for r in records if r["verdict"] is not None]
    assert {r["id"] for r in ran} == set(QUICK_CLAIMS)
    assert set(not_run(records)) == set(every) - set(QUICK_CLAIMS)
    counts = verdict_counts(records)
    assert sum(counts.values()) == len(QUICK_CLAIMS)
    assert counts["refuted"] >= 1 and counts["proved"] >= 1 and counts["conditional"] >= 1
    rows = {r[0]: r for r in claim_rows(records)}
    assert rows["sec4-init-typo"][3] == "refuted"
    assert rows["kinematics-polar"][3] == "not run (quick mode)"
    assert rows["closed-loop-local"][3] == "not run (quick mode)"
    assert rows["order-v2"][4].startswith("K_phi >= 1/s")


def test_panel_inlines_png_and_keeps_html(tmp_path) -> None:
    import base64

    import matplotlib.pyplot as plt

    from analysis.notebook_support import panel

    png = figure_png(plt.figure())
    (tmp_path / "f.png").write_bytes(png)
    out = panel("<p>hi</p>", png, tmp_path / "f.png")
    assert out.count("data:image/png;base64,") == 2 and "<p>hi</p>" in out
    b64 = out.split("base64,")[1].split('"')[0]
    assert base64.b64decode(b64) == png
    with pytest.raises(ValueError, match="PNG"):
        panel(b"GIF89a")
