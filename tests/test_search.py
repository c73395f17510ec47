"""A robot without a belief stands still, then turns in place to look for the target or a
teammate (``localization.search``), by one rule for the loop and for one robot's agent."""

from __future__ import annotations

import math

import numpy as np
import pytest

import encircle_core as ec
from encircle_core.sim import search
from encircle_core.sim.search import SearchParams


def _facing_away(duration: float, **search_keys: float) -> ec.Scenario:
    """paper-fig4's three robots from the start, robot 3 put 1.5 m from the target facing
    away from it (and from its teammates about it): it sees no carrier."""
    sc = ec.load_scenario("paper-fig4")
    robots = [{"id": r.id, "pose": list(r.pose)} for r in sc.robots if r.active]
    robots[2]["pose"] = [1.5 * math.cos(2.5), 1.5 * math.sin(2.5), 2.5]
    changes = {"duration": duration, "events": [], "robots": robots}
    if search_keys:
        changes["localization"] = {"search": search_keys}
    return sc.replace(**changes)


def test_the_wait_grows_without_a_belief_and_restarts_with_one() -> None:
    params = SearchParams(after=0.1, turn_rate=0.4)
    waited = 0.0
    for _ in range(2):
        waited = search.waited(waited, True, 0.05)
        assert search.turn_rate(waited, params) == 0.0  # 0.05, then 0.1: not beyond after
    waited = search.waited(waited, True, 0.05)
    assert search.turn_rate(waited, params) == 0.4
    assert search.waited(waited, False, 0.05) == 0.0
    rows = search.waited(np.array([0.1, 0.1]), np.array([True, False]), 0.05)
    np.testing.assert_array_equal(search.turn_rate(rows, params), [0.4, 0.0])
    assert search.turn_rate(1.0, SearchParams(turn_rate=0.0)) == 0.0


@pytest.mark.slow
def test_a_robot_that_sees_nothing_turns_after_the_wait_and_localizes() -> None:
    run = ec.simulate(_facing_away(15.0)).arrays
    t, omega = run["t"], run["cmd"][:, 2, 1]
    after = SearchParams().after
    assert (omega[t < after - 1e-9] == 0.0).all()
    assert omega[(t >= after) & (t < 6.0)].min() == SearchParams().turn_rate
    xy = run["pose"][(t >= after) & (t < 6.0), 2, :2]
    assert np.ptp(xy, axis=0).max() < 1e-12  # in place
    seen = np.isfinite(run["est_polar"][:, 2, 0])
    assert seen.any() and t[seen][0] > after  # it found a carrier by turning
    still = ec.simulate(_facing_away(15.0, turn_rate=0.0)).arrays
    assert np.isnan(still["est_polar"][:, 2, 0]).all()  # standing still, it never does
    assert (still["cmd"][:, 2] == 0.0).all()


@pytest.mark.slow
def test_a_hand_loop_over_agents_with_a_searching_robot_reproduces_simulate() -> None:
    from test_robot_agent import _hand_loop

    sc = _facing_away(12.0)
    poses, agents = _hand_loop(sc)
    run = ec.simulate(sc)
    turned = abs(run.arrays["pose"][-1, 2, 2] - run.arrays["pose"][0, 2, 2])
    assert turned > 1.0 and agents[2].belief is not None  # it searched and localized
    np.testing.assert_allclose(poses, run.arrays["pose"], rtol=0, atol=1e-9)


def test_a_negative_turn_rate_is_one_line() -> None:
    with pytest.raises(ec.ConfigError) as err:
        _facing_away(1.0, turn_rate=-0.1, after=0.0)
    lines = str(err.value).splitlines()
    assert len(lines) == 2 and "localization.search.turn_rate" in str(err.value) and \
        "localization.search.after" in str(err.value)
