"""Fig. 6: a target moving at a tenth of the robots' speed is still encircled."""

import numpy as np

from encircle_core.sim.metrics import formation_series
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate


def test_moving_target_is_encircled():
    sc = load_scenario("paper-fig6")
    run = simulate(sc, duration=400.0, localization="ideal")
    a = run.arrays
    speed = np.hypot(*np.diff(a["target"], axis=0).T) / np.diff(a["t"])
    robot_speed = sc.planner.R * sc.planner.Omega
    assert 0.08 < speed.max() / robot_speed <= 0.1 + 1e-9  # a tenth of the robots' speed
    s = formation_series(a["t"], a["pose"], a["active"], a["target"])
    moving = (a["t"] > 150) & (a["t"] < 300)  # well after the start, target in motion
    rho = s["rho"][moving]
    assert np.abs(rho - sc.planner.R).max() < 0.05 * sc.planner.R
    gap = s["gap_dist"][moving]
    want = 2 * sc.planner.R * np.sin(np.pi / 4)
    assert np.abs(gap - want).max() < 0.08 * want
