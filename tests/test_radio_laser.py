"""Radio loss and delay in the laser loop: the shared detections and odometry arrive late
or not at all, the robots still localize (and repeat for a seed)."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.sim.estimation_metrics import estimation_errors
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate


def _fig4(duration, **radio):
    sc = load_scenario("paper-fig4")
    return sc.replace(radio={**sc.radio.model_dump(), **radio}, duration=duration)


@pytest.fixture(scope="module")
def lossy():
    return simulate(_fig4(30.0, loss=0.3, delay=0.2), localization="laser", seed=3)


def test_estimates_hold_under_loss_and_delay(lossy):
    """Millimetric typical error; a wrong hypothesis may dominate for some seconds (a
    marker hidden by another robot: seed 3 has one 9 cm spell of robot 1 at 18-28 s)."""
    a = lossy.arrays
    e_rho, e_phi = estimation_errors(a)
    late = a["t"] >= 10.0
    on = a["active"][-1]
    assert np.isfinite(e_rho[late][:, on]).all()
    r, p = np.abs(e_rho[late][:, on]), np.abs(e_phi[late][:, on])
    assert np.median(r) < 0.005 and np.median(p) < np.deg2rad(0.5)
    assert np.mean((r < 0.03) & (p < np.deg2rad(3.0))) > 0.75


def test_delay_postpones_the_first_fix(lossy):
    ideal = simulate(_fig4(3.0), localization="laser", seed=3)
    late = lossy.metrics["localization"]["first_estimate_time"]
    now = ideal.metrics["localization"]["first_estimate_time"]
    assert now["1"] is not None and late["1"] is not None
    assert late["1"] >= now["1"] + 0.2 - 1e-9  # the target's detections arrive 0.2 s late


def test_lossy_laser_run_repeats_for_a_seed():
    sc = _fig4(3.0, loss=0.3, delay=0.1, burst={"p_good_to_bad": 0.05,
                                               "p_bad_to_good": 0.3, "loss_bad": 0.8})
    a = simulate(sc, localization="laser", seed=4).arrays
    b = simulate(sc, localization="laser", seed=4).arrays
    c = simulate(sc, localization="laser", seed=5).arrays
    assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)
    assert not np.array_equal(a["pose"], c["pose"], equal_nan=True)
