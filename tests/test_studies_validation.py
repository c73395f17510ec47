"""Theory-against-simulation measurements of analysis.studies.validation."""

from __future__ import annotations

import numpy as np
import pytest

import encircle_core as ec
from analysis.studies.validation import (
    decay_fits,
    fit_decay_rate,
    l2_gain,
    noise_amplification,
    phase_error_norm,
)
from analysis.tuning import scenario_from_sliders
from proofs.lyapunov.ring import Gains


def test_fit_recovers_a_known_rate_above_the_noise_floor() -> None:
    t = np.linspace(0, 100, 1001)
    rng = np.random.default_rng(0)
    e = 2.0 * np.exp(-0.3 * t) + 0.5 * np.exp(-3 * t) + 1e-4 * np.abs(rng.standard_normal(1001))
    fit = fit_decay_rate(t, e)
    assert fit is not None and fit["rate"] == pytest.approx(0.3, rel=0.02)
    assert fit["floor"] > 1e-5
    assert fit_decay_rate(t[:10], e[:10]) is None


def test_decay_after_each_event_is_the_predicted_slowest_mode() -> None:
    base = ec.load_scenario("paper-fig4")
    sc = base.replace(events=[{"time": 60.0, "kind": "join", "robot": 4}], duration=160.0)
    run = ec.simulate(sc, localization="ideal")
    fits = decay_fits(run, "ref")
    assert [f["n"] for f in fits] == [3, 4]
    for f in fits:
        assert f["measured"] == pytest.approx(f["predicted_sampled"], rel=0.02)
        assert f["predicted_continuous"] == pytest.approx(0.1 * (1 - np.cos(2 * np.pi / f["n"])))
    assert fits[0]["measured"] != pytest.approx(fits[1]["predicted_sampled"], rel=0.2)
    robots = decay_fits(run, "pose")
    assert all(f["measured"] is not None for f in robots)
    with pytest.raises(ValueError, match="source"):
        phase_error_norm(run, "truth")


@pytest.mark.parametrize("version", [1, 2])
def test_noise_amplification_stays_below_and_near_the_l2_gain(version: int) -> None:
    sc = scenario_from_sliders(version=version, n=4, K_phi=0.3, s=6.0)
    out = noise_amplification(sc, 4, 1e-3, np.random.default_rng(1), horizon=150.0)
    assert out["gain"] == pytest.approx(1.0, rel=1e-3)  # even n: max |cos| = 1
    assert 0.9 * out["gain"] < out["worst"] <= out["gain"] * (1 + 1e-3)
    assert out["white"] < out["worst"] and out["rms_error_white"] < out["rms_bound_white"]


def test_sweep_and_bounded_real_lemma_agree() -> None:
    g = Gains(K_phi=0.5, K_Omega=0.1)
    sweep, _ = l2_gain(3, 5, g, "sweep")
    brl, _ = l2_gain(3, 5, g, "brl")
    assert sweep <= brl * (1 + 1e-6) and brl == pytest.approx(sweep, rel=1e-2)

