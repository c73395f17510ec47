"""Fig. 3: reference trajectories of the flow of (2),(3) for 6 robots from a generic
start reach the regular formation on the circle quickly."""

import numpy as np

from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate


def test_fig3_reference_trajectories():
    sc = load_scenario("paper-fig3")
    run = simulate(sc, localization="ideal")
    a = run.arrays
    # the robots ride their references exactly
    rel = a["pose"][..., :2] - a["target"][:, None, :]
    assert np.allclose(np.hypot(rel[..., 0], rel[..., 1]), a["ref"][..., 0], atol=1e-9)
    w = run.metrics["windows"][-1]
    assert w["n"] == 6
    assert w["target_distance_max_rel_err"] < 0.02
    assert w["consecutive_distance_max_rel_err"] < 0.02
    # the initial phase order is kept all along (Version 1)
    phase = np.arctan2(rel[..., 1], rel[..., 0])
    order = [tuple(np.roll(np.argsort(np.mod(p, 2 * np.pi)),
                           -int(np.argmin(np.argsort(np.mod(p, 2 * np.pi)))))) for p in phase]
    assert len(set(order)) == 1
