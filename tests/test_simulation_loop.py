"""One simulation loop for every localization strategy: determinism (same seed, same
arrays; another seed, another laser run), a strategy is all that differs between the modes,
and a robot without a belief stands still off the ring."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import _run_loop, simulate
from encircle_core.sim.strategies import Belief, IdealLocalization, make_localization


@pytest.fixture(scope="module")
def fig4():
    return load_scenario("paper-fig4")


def _same(a, b):
    return all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


@pytest.mark.parametrize("mode", ["ideal", "laser"])
def test_same_seed_same_arrays(fig4, mode):
    a = simulate(fig4, localization=mode, duration=4.0, seed=5).arrays
    b = simulate(fig4, localization=mode, duration=4.0, seed=5).arrays
    assert _same(a, b)


def test_other_seed_other_laser_run_same_ideal_run(fig4):
    a = simulate(fig4, localization="laser", duration=4.0, seed=5).arrays
    b = simulate(fig4, localization="laser", duration=4.0, seed=6).arrays
    assert not _same(a, b)
    c = simulate(fig4, localization="ideal", duration=4.0, seed=5).arrays
    d = simulate(fig4, localization="ideal", duration=4.0, seed=6).arrays
    assert _same(c, d)  # the ideal loop draws nothing


class _Blind(IdealLocalization):
    """Ideal, except that robot column ``blind`` has no belief before ``until`` s."""

    def __init__(self, blind: int, until: float, dt: float) -> None:
        self.blind, self.until_step, self.k = blind, round(until / dt), 0

    def sense(self, k, world):
        self.k = k

    def believe(self, world, cols):
        b = super().believe(world, cols)
        if self.k < self.until_step:
            b.pose[cols == self.blind] = np.nan
            b.polar[cols == self.blind] = np.nan
        return Belief(b.pose, b.polar)


def test_the_strategy_is_all_that_differs(fig4):
    sc = fig4.replace(duration=20.0)
    ref = simulate(sc, localization="ideal", backend="reference").arrays
    assert _same(_run_loop(sc, IdealLocalization(), np.random.default_rng(0),
                           backend="reference").arrays, ref)
    a = _run_loop(sc, _Blind(1, 5.0, sc.dt), np.random.default_rng(0)).arrays
    early = a["t"] < 5.0 - 1e-9
    assert np.all(np.isnan(a["est_polar"][early, 1]))
    assert np.all(a["cmd"][early, 1] == 0.0)
    assert np.all(a["pose"][early, 1] == a["pose"][0, 1])  # it stands still
    assert np.all(np.isnan(a["ref"][early, 1]))  # and is not on the ring
    assert np.isfinite(a["est_polar"][~early, 1]).all()
    assert not np.array_equal(a["pose"][~early], ref["pose"][~early])


def test_unknown_mode_is_one_line(fig4):
    with pytest.raises(ConfigError, match="unknown localization 'sonar'"):
        make_localization("sonar", fig4, [1, 2], np.random.default_rng(0))
