"""Localization through teammates: a robot with no filter on the target takes its pose in
the target's frame through a teammate that has one (the paper's subnets, Sec. 5), by one
rule for the agents and the reference, capped in hops, off with ``max_hops: 0``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import encircle_core as ec
from encircle_core.control.geometry import polar_of_pose
from encircle_core.localization.chaining import (
    ChainParams,
    TargetEstimate,
    chained_estimate,
)
from encircle_core.localization.multi_ekf import MultiEKF
from encircle_core.localization.se2 import compose, inverse, relative_pose
from encircle_core.sim.agent import TARGET, AgentParams
from encircle_core.sim.messages import Broadcast
from encircle_core.sim.robot_agent import Agent
from encircle_core.sim.simulate import run_strategy
from encircle_core.sim.strategies import make_localization

LAST = 12  # the last scan of the hand-made situation

#: chaining on without the confirming travel (the hand-made filters have seen no motion)
ON_PARAMS = dataclasses.replace(AgentParams(), chaining=ChainParams(max_hops=3,
                                                                    confirm_travel=0.0))


def _walk(rng: np.random.Generator, start: tuple[float, float, float], steps: int
          ) -> np.ndarray:
    """World poses at scans 0..steps-1 of a carrier wandering from ``start``."""
    poses = [np.array(start, dtype=float)]
    for _ in range(steps - 1):
        poses.append(compose(poses[-1], rng.normal([0.03, 0.0, 0.0], [0.01, 0.01, 0.05])))
    return np.array(poses)


def _increments(world: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    """``U(0) .. U(last)``: U(0) the zero pose, U(s) from scan s-1 to scan s."""
    out = [(0.0, 0.0, 0.0)] + [tuple(relative_pose(a, b).tolist())
                               for a, b in zip(world[:-1], world[1:], strict=True)]
    return tuple(out)  # type: ignore[return-value]


class Situation:
    """Robot 1 holds a filter only on robot 2 (at scan ``f``, hypothesis exact), robot 2
    broadcasts the target exactly as it stood at scan ``g``; the target moves. Every
    number is from the world poses, so the chained pose must be the truth."""

    def __init__(self, f: int, g: int, seed: int = 4, params: AgentParams | None = None,
                 weight: float = 1.0) -> None:
        rng = np.random.default_rng(seed)
        n = LAST + 1
        self.world = {1: _walk(rng, (2.0, 1.3, -1.9), n), 2: _walk(rng, (1.0, 0.0, 2.1), n),
                      TARGET: _walk(rng, (0.0, 0.0, 0.0), n)}
        self.partial = {c: tuple(rng.normal(0.0, 0.01, 3).tolist()) for c in self.world}
        agent = Agent(1, params or ON_PARAMS)
        inc = _increments(self.world[1])
        for s in range(n):
            agent.read_odometry(inc[s])
            agent.read_detections(s, None)  # type: ignore[arg-type]
        agent.read_odometry(self.partial[1])
        x_12 = relative_pose(self.world[1][f], self.world[2][f])
        weights = None if weight == 1.0 else [weight, 1.0 - weight]
        poses = [x_12] if weights is None else [x_12, x_12 + 0.5]
        agent.localizer.filters[2] = MultiEKF(poses, [np.eye(3) * 1e-4] * len(poses),
                                              weights, agent.params.ekf)
        agent.localizer.at[2] = f
        est_2 = tuple(relative_pose(self.world[2][g], self.world[TARGET][g]).tolist())
        self.estimate = TargetEstimate(g, est_2, 0)  # type: ignore[arg-type]
        agent.held = {c: Broadcast(c, LAST, None, 0, _increments(self.world[c]),
                                   self.partial[c], self.estimate if c == 2 else None)
                      for c in (2, TARGET)}
        self.agent, self.f, self.g = agent, f, g

    def truth(self) -> np.ndarray:
        """Robot 1's pose now in the target's frame."""
        now = {c: compose(self.world[c][LAST], self.partial[c]) for c in (1, TARGET)}
        return relative_pose(now[TARGET], now[1])

    def composed(self) -> np.ndarray:
        """The chained pose computed here with numpy, step by step from the messages."""
        inc = {c: np.array(self.agent.held[c].increments) for c in (2, TARGET)}
        lo, hi = min(self.f, self.g), max(self.f, self.g)
        m_2, t = np.zeros(3), np.zeros(3)
        for s in range(lo + 1, hi + 1):
            m_2, t = compose(m_2, inc[2][s]), compose(t, inc[TARGET][s])
        if self.g < self.f:
            m_2, t = inverse(m_2), inverse(t)
        x_12 = self.agent.localizer.filters[2].dominant()[0]
        target_at_f = compose(compose(compose(x_12, m_2), self.estimate.pose), inverse(t))
        own, theirs = np.zeros(3), np.zeros(3)
        for s in range(self.f + 1, LAST + 1):
            own = compose(own, self.agent.increments[s])
            theirs = compose(theirs, inc[TARGET][s])
        own = compose(own, self.partial[1])
        theirs = compose(theirs, self.partial[TARGET])
        return inverse(compose(compose(inverse(own), target_at_f), theirs))


@pytest.mark.parametrize(("f", "g"), [(9, 11), (11, 7), (10, 10)],
                         ids=["estimate-newer", "estimate-older", "same-scan"])
def test_a_robot_that_sees_only_a_teammate_takes_its_pose_through_it(f, g) -> None:
    sit = Situation(f, g)
    got = sit.agent.pose_in_target_frame()
    assert got is not None
    np.testing.assert_allclose(got, sit.composed(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got, sit.truth(), rtol=0, atol=1e-12)
    sent = sit.agent.sent_estimate()
    assert sent is not None and (sent.scan, sent.hops) == (f, 1)


def test_with_chaining_off_a_robot_without_a_filter_on_the_target_has_no_pose() -> None:
    off = dataclasses.replace(AgentParams(), chaining=ChainParams(max_hops=0))
    sit = Situation(9, 11, params=off)
    assert sit.agent.pose_in_target_frame() is None
    assert sit.agent.sent_estimate() is None


def test_a_filter_below_the_dominance_threshold_is_not_chained_through() -> None:
    assert Situation(9, 11, weight=0.7).agent.pose_in_target_frame() is None
    assert Situation(9, 11, weight=0.9).agent.pose_in_target_frame() is not None


def test_a_filter_that_has_not_seen_the_confirming_travel_is_not_chained_through() -> None:
    confirm = dataclasses.replace(ON_PARAMS, chaining=ChainParams(max_hops=3,
                                                                  confirm_travel=0.5))
    sit = Situation(9, 11, params=confirm)
    sit.agent.localizer.travel[2] = 0.49
    assert sit.agent.pose_in_target_frame() is None and sit.agent.sent_estimate() is None
    sit.agent.localizer.travel[2] = 0.5
    np.testing.assert_allclose(sit.agent.pose_in_target_frame(), sit.truth(), rtol=0,
                               atol=1e-12)


def test_a_teammate_whose_increments_do_not_reach_the_estimate_is_skipped() -> None:
    sit = Situation(9, 11)
    held = sit.agent.held[2]
    sit.agent.held[2] = dataclasses.replace(held, first=11, increments=held.increments[11:])
    assert sit.agent.pose_in_target_frame() is None


def test_a_robot_with_its_own_filter_on_the_target_uses_its_own() -> None:
    sit = Situation(9, 11)
    agent = sit.agent
    wrong = relative_pose(sit.world[1][8], sit.world[TARGET][8]) + [0.3, -0.2, 0.1]
    agent.localizer.filters[TARGET] = MultiEKF([wrong], [np.eye(3) * 1e-4], None,
                                               agent.params.ekf)
    agent.localizer.at[TARGET] = 8
    np.testing.assert_array_equal(agent.pose_in_target_frame(),
                                  agent.pose_from_estimate(agent.target_estimate()))
    assert np.abs(agent.pose_in_target_frame() - sit.truth()).max() > 0.05
    held_pose = tuple(agent.localizer.filters[TARGET].x[0].tolist())
    assert agent.sent_estimate() == TargetEstimate(8, held_pose, 0)


DEFAULT = ChainParams(max_hops=3, confirm_travel=0.0)


def _offers(table: dict[int, tuple[int, float]], params: ChainParams = DEFAULT,
            spanned: frozenset[int] = frozenset({1, 2, 3, 4, 5})) -> int | None:
    """The teammate :func:`chained_estimate` picks among ``{j: (hops, weight)}`` (its id
    is written into the estimate's x to tell them apart)."""
    got = chained_estimate(
        table, lambda j: (5, (0.0, 0.0, 0.0), table[j][1]),
        lambda j: TargetEstimate(5, (float(j), 0.0, 0.0), table[j][0]),
        lambda j, scans: [] if j in spanned else None, lambda scans: [], params)
    return None if got is None else int(got.pose[0])


def test_the_fewest_hops_then_the_heaviest_dominant_then_the_lowest_id_is_chosen() -> None:
    assert _offers({3: (1, 0.99), 4: (0, 0.81)}) == 4
    assert _offers({3: (1, 0.85), 2: (1, 0.95), 5: (2, 1.0)}) == 2
    assert _offers({4: (0, 0.9), 2: (0, 0.9), 3: (0, 0.9)}) == 2
    assert _offers({4: (0, 0.9), 2: (0, 0.95)}, spanned=frozenset({4})) == 4
    assert _offers({4: (0, 0.79)}) is None


def test_the_hop_count_is_capped() -> None:
    assert _offers({2: (2, 1.0)}) == 2  # through it: 3 hops, the default cap
    assert _offers({2: (3, 1.0)}) is None
    assert _offers({2: (0, 1.0), 3: (1, 1.0)}, ChainParams(max_hops=1)) == 2
    assert _offers({3: (1, 1.0)}, ChainParams(max_hops=1)) is None
    assert _offers({2: (0, 1.0)}, ChainParams(max_hops=0)) is None


def test_a_stale_estimate_passed_around_a_loop_dies_at_the_cap() -> None:
    """Robots 1 and 2 hold filters on each other and none on the target; 2 broadcasts an
    estimate once (as a robot whose own filter on the target just went). Passed back and
    forth it gains a hop each period, and after ``max_hops`` periods nobody has one."""
    params = ON_PARAMS
    agents = {}
    for rid, other in ((1, 2), (2, 1)):
        a = Agent(rid, params)
        a.read_detections(0, None)  # type: ignore[arg-type]
        a.localizer.filters[other] = MultiEKF([[1.0, 0.0, np.pi]], [np.eye(3) * 1e-4], None,
                                              params.ekf)
        a.localizer.at[other] = 0
        agents[rid] = a
    sent = {1: agents[1].broadcast(),
            2: dataclasses.replace(agents[2].broadcast(),
                                   estimate=TargetEstimate(0, (0.5, 0.0, 0.0), 0))}
    hops = []
    for _ in range(6):
        for rid, a in agents.items():
            a.held = {j: b for j, b in sent.items() if j != rid}
        sent = {rid: a.broadcast() for rid, a in agents.items()}
        hops.append(tuple(None if b.estimate is None else b.estimate.hops
                          for b in sent.values()))
    assert hops == [(1, None), (None, 2), (3, None), (None, None), (None, None),
                    (None, None)]
    assert all(a.pose_in_target_frame() is None for a in agents.values())


# --- the laser loop ---------------------------------------------------------------------

def _line_up(max_hops: int | None = 3, duration: float = 12.0) -> ec.Scenario:
    """Robot 1 sees the target and is seen by it; robot 2, joining at 1 s 2.25 m from
    the target (beyond the laser's 2 m range), sees only robot 1, which sees it (its
    filter on robot 1 has seen the confirming 0.5 m of travel from about 10 s)."""
    sc = ec.load_scenario("paper-fig4")
    changes = {"duration": duration, "events": [{"time": 1.0, "kind": "join", "robot": 2}],
               "robots": [{"id": 1, "pose": [1.0, 0.0, 2.0944], "active": True},
                          {"id": 2, "pose": [1.5814, 1.5975, -1.9199], "active": False}]}
    if max_hops is not None:
        changes["localization"] = {"chaining": {"max_hops": max_hops}}
    return sc.replace(**changes)


def _runs(sc: ec.Scenario) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for onboard in ("team", "reference"):
        rng = np.random.default_rng(sc.seed)
        loc = make_localization("laser", sc, [r.id for r in sc.robots], rng, onboard)
        out[onboard] = run_strategy(sc, loc, rng).arrays
    return out


@pytest.fixture(scope="module")
def line_up_runs() -> dict[str, dict[str, np.ndarray]]:
    return _runs(_line_up())


def test_in_the_laser_loop_a_joining_robot_out_of_the_targets_range_localizes_through_a_teammate(
        line_up_runs) -> None:
    run = line_up_runs["team"]
    about_target = run["pose"][-1, 1] - [*run["target"][-1], 0.0]  # its heading is 0
    truth = polar_of_pose(about_target[None, :])[0]
    est = run["est_polar"][-1, 1]
    assert np.isfinite(est).all()
    assert abs(est[0] - truth[0]) < 0.05  # rho [m]
    assert np.abs(np.angle(np.exp(1j * (est[1:] - truth[1:])))).max() < 0.05  # [rad]
    off = ec.simulate(_line_up(max_hops=0)).arrays
    assert np.isnan(off["est_polar"][-1, 1]).all()  # it never sees the target: no pose


def test_the_batched_team_gives_the_reference_numbers_through_a_teammate(
        line_up_runs) -> None:
    for key, ref in line_up_runs["reference"].items():
        np.testing.assert_array_equal(line_up_runs["team"][key], ref, err_msg=key)


def test_localizing_through_a_teammate_is_deterministic(line_up_runs) -> None:
    again = ec.simulate(_line_up()).arrays
    for key, ref in line_up_runs["team"].items():
        np.testing.assert_array_equal(again[key], ref, err_msg=key)
