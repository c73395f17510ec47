"""The laser figures render and return the numbers they plot."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.figures.scan import detection_statistics_figure, plot_scan


@pytest.mark.slow
def test_plot_scan_writes_png_with_detections(tmp_path):
    out = plot_scan(tmp_path / "scan.png", np.random.default_rng(0))
    assert (tmp_path / "scan.png").stat().st_size > 10_000
    # the four markers in view are found, and the marker-size post is a false positive
    assert out["n_markers_in_view"] == 4 and out["n_detections"] == 5


@pytest.mark.slow
def test_detection_statistics_figure(tmp_path):
    out = detection_statistics_figure(tmp_path / "stats.png", np.random.default_rng(1), n=800)
    assert (tmp_path / "stats.png").stat().st_size > 10_000
    assert out["pd_range"].shape == (len(out["range_edges"]) - 1,)
    assert out["pd_range"][-1] == 0.0 and np.nanmax(out["pd_angle"]) > 0.9
    assert out["nees_80"]["n"] > 400 and 1.5 < out["nees_80"]["mean"] < 2.6
