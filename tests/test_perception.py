"""The perception set D_p as data."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.sensing import LaserParams, PerceptionSet


def test_contains_sector_radius_and_blind_zone():
    dp = PerceptionSet()
    pts = np.array([[1.0, 0.0], [0.0, 1.9], [-1.0, 0.0], [2.01, 0.0], [0.01, 0.0],
                    [np.cos(2.0), np.sin(2.0)], [np.cos(2.2), np.sin(2.2)]])
    np.testing.assert_array_equal(dp.contains(pts),
                                  [True, True, False, False, False, True, False])
    assert dp.contains(np.zeros((4, 5, 2)) + [1.0, 0.5]).shape == (4, 5)
    assert np.isclose(dp.central_angle, np.deg2rad(240))
    assert np.isclose(dp.blind_angle, np.deg2rad(120))


def test_extra_blind_sector():
    dp = PerceptionSet(blind_sectors=((0.1, 0.3),))
    assert not dp.contains([[np.cos(0.2), np.sin(0.2)]])[0]
    assert dp.contains([[np.cos(0.4), np.sin(0.4)]])[0]
    assert not dp.meets_section5(0.5, 3)


def test_laser_perception_set_matches_beams():
    laser = LaserParams()
    dp = laser.perception_set()
    a = laser.beam_angles
    assert dp.contains_polar(np.ones_like(a), a).all()  # every beam is inside D_p
    assert not dp.contains_polar(1.0, a[-1] + 1e-6) and not dp.contains_polar(1.0, a[0] - 1e-6)
    assert dp.radius == laser.max_range and dp.min_range == laser.min_range


@pytest.mark.parametrize(("R", "n", "radius", "half", "ok"), [
    (0.5, 3, 2.0, np.deg2rad(120), True),     # paper: 240 deg, 2 m
    (0.5, 3, 0.8, np.deg2rad(120), False),    # 2 R sin(pi/3) = 0.866 > 0.8
    (0.5, 6, 0.5, np.deg2rad(120), True),     # 2 R sin(pi/6) = R
    (0.5, 3, 2.0, np.pi / 2, False),          # exactly pi is not pi + epsilon
])
def test_meets_section5(R, n, radius, half, ok):
    assert PerceptionSet(radius=radius, half_angle=half).meets_section5(R, n) is ok


@pytest.mark.parametrize("kw", [{"radius": -1.0}, {"half_angle": 4.0}, {"min_range": 3.0},
                                {"blind_sectors": ((0.3, 0.1),)}])
def test_bad_parameters(kw):
    with pytest.raises(ConfigError, match=next(iter(kw)).split("_")[0]):
        PerceptionSet(**kw)
