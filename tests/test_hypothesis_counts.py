"""run.npz records how many hypotheses each robot's multi-EKFs hold (laser loop), NaN with
ideal localization; the estimation figure gains its panel for them."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.plots import plot_estimation
from encircle_core.sim.runfile import read_run, save_run
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate


@pytest.mark.slow
def test_hypotheses_recorded_in_the_laser_loop_and_plotted(tmp_path):
    run = simulate(load_scenario("paper-fig4"), duration=20.0, seed=0)
    h, act = run.arrays["hypotheses"], run.arrays["active"]
    assert np.all(np.isnan(h[~act]))
    late = run.arrays["t"] > 10.0
    # 3 robots and the target: every robot filters the target and its 2 teammates
    assert np.all(h[late][:, act[-1]] >= 3)
    assert h[0, act[0]].max() <= np.nanmax(h[late])  # filters come as scans are registered
    save_run(run, tmp_path)
    arrays, info = read_run(tmp_path)
    np.testing.assert_array_equal(arrays["hypotheses"], h)
    png = plot_estimation(arrays, info, tmp_path / "est.png")
    assert png.stat().st_size > 20_000


def test_ideal_localization_holds_no_hypotheses():
    run = simulate(load_scenario("paper-fig4"), localization="ideal", duration=5.0, seed=0)
    assert np.all(np.isnan(run.arrays["hypotheses"]))
