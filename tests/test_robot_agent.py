"""One robot's software as one object: a loop over ``ec.Agent`` objects reproduces
``ec.simulate``, the batched team gives the reference on-board code's numbers, and the
agents share no mutable state."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import encircle_core as ec
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import run_strategy
from encircle_core.sim.strategies import LaserLocalization, TeamLocalization, make_localization


def _three_robots(duration: float) -> ec.Scenario:
    sc = ec.load_scenario("paper-fig4")
    return sc.replace(duration=duration, events=[],
                      robots=[{"id": r.id, "pose": list(r.pose)} for r in sc.robots
                              if r.active])


def _hand_loop(sc: ec.Scenario) -> tuple[np.ndarray, list[ec.Agent]]:
    """Three agents, the cooperating target's carrier, the unicycle, the laser and the
    ideal radio (everyone in range hears everyone), by hand: the recorded poses."""
    world = ec.SensorWorld(sc)
    agents = [ec.Agent.from_scenario(sc, r.id) for r in sc.robots]
    target = ec.Carrier.from_scenario(sc, ec.TARGET)
    pose = np.array([r.pose for r in sc.robots])
    still = np.array([*sc.target.position, 0.0])
    odometry = [None] * (len(agents) + 1)
    poses = []
    steps = int(round(sc.duration / sc.dt))
    for k in range(steps + 1):
        t = k * sc.dt
        carriers = np.vstack([pose, still])
        scans = world.scans(k, carriers)
        sent = [c.sense(t, None if scans is None else scans[n], odometry[n])
                for n, c in enumerate([*agents, target])]
        phases = [a.plan(sent) for a in agents]
        commands = [a.act(phases) for a in agents]
        poses.append(pose.copy())
        if k == steps:
            break
        moved = ec.unicycle_step(pose, np.array([c.v for c in commands]),
                                 np.array([c.omega for c in commands]), sc.dt)
        odometry = list(world.odometry(carriers, np.vstack([moved, still])))
        pose = moved
    return np.array(poses)[::sc.record_every], agents


@pytest.mark.slow
def test_a_hand_loop_over_three_agents_reproduces_simulate() -> None:
    sc = _three_robots(30.0)
    poses, agents = _hand_loop(sc)
    run = ec.simulate(sc)
    moved = np.abs(run.arrays["pose"][-1] - run.arrays["pose"][0]).max()
    assert moved > 0.5  # the robots localized and drove: the comparison is not vacuous
    assert all(a.belief is not None for a in agents)
    np.testing.assert_allclose(poses, run.arrays["pose"], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_a_hand_loop_over_agents_with_their_own_gains_reproduces_simulate() -> None:
    """Robots with their own planner gains: each agent computes its neighbours' phase
    rates with the neighbours' gains (their phase messages carry them), as the loop's
    batch does."""
    sc = _three_robots(30.0)
    own = [{"K_phi": 0.3}, {"Omega": 0.1, "K_rho": 0.2}, None]
    sc = sc.replace(robots=[{"id": r.id, "pose": list(r.pose), "planner": g}
                            for r, g in zip(sc.robots, own, strict=True)])
    poses, agents = _hand_loop(sc)
    run = ec.simulate(sc)
    assert all(a.belief is not None for a in agents)
    np.testing.assert_array_equal(poses, run.arrays["pose"])
    same = ec.simulate(sc.replace(robots=[{"id": r.id, "pose": list(r.pose)}
                                          for r in sc.robots]))
    assert np.abs(same.arrays["pose"] - run.arrays["pose"]).max() > 1e-3  # the gains act


@pytest.mark.slow
def test_a_hand_loop_with_another_seed_differs() -> None:
    """The comparison above can fail: another seed's sensing gives other poses."""
    sc = _three_robots(15.0)
    poses, _ = _hand_loop(sc)
    other = ec.simulate(sc, seed=sc.seed + 1)
    assert np.abs(poses - other.arrays["pose"]).max() > 1e-6


def _both(sc: ec.Scenario) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for onboard in ("team", "reference"):
        rng = np.random.default_rng(sc.seed)
        loc = make_localization("laser", sc, [r.id for r in sc.robots], rng, onboard)
        assert isinstance(loc, TeamLocalization) == (onboard == "team")
        out[onboard] = run_strategy(sc, loc, rng).arrays
    return out


@pytest.mark.slow
@pytest.mark.parametrize("changes", [
    {"duration": 60.0, "events": [{"time": 20.0, "kind": "join", "robot": 4},
                                  {"time": 40.0, "kind": "kidnap", "robot": 1}]},
    {"duration": 40.0, "radio": {"loss": 0.3, "delay": 0.2}},
    {"duration": 10.0, "localization": {"filter": {"backend": "reference"}}},
], ids=["join-and-kidnap", "lossy-delayed-radio", "numpy-filters"])
def test_the_batched_team_gives_the_reference_numbers(changes) -> None:
    runs = _both(load_scenario("paper-fig4").replace(**changes))
    for key, ref in runs["reference"].items():
        np.testing.assert_array_equal(runs["team"][key], ref, err_msg=key)
    assert np.isfinite(runs["team"]["est_polar"]).any()


@pytest.mark.slow
@pytest.mark.parametrize("changes", [
    {"duration": 150.0, "seed": 5},
    {"duration": 60.0, "radio": {"loss": 0.3, "delay": 0.2},
     "events": [{"time": 20.0, "kind": "join", "robot": 4},
                {"time": 40.0, "kind": "kidnap", "robot": 2}]},
], ids=["150s", "lossy-delayed-radio-join-and-kidnap"])
def test_the_batched_team_gives_the_reference_numbers_with_a_silent_target(changes) -> None:
    """The silent target's software (identification, phase frames) on the agents gives
    the shared-state reference's numbers."""
    runs = _both(load_scenario("noncooperating").replace(**changes))
    for key, ref in runs["reference"].items():
        np.testing.assert_array_equal(runs["team"][key], ref, err_msg=key)
    identified = np.isfinite(runs["team"]["est_polar"][-1, :, 0])
    assert identified.sum() >= 2  # robots locked on the target: the frames were in use


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper-fig4", "noncooperating"])
def test_the_batched_team_scans_a_silent_robot_like_body_as_the_reference(name) -> None:
    """A marker carried by a body that neither scans nor talks (``world.clutter`` with a
    marker: a robot that fell silent) is in every carrier's scan on the team too."""
    sc = load_scenario(name).replace(duration=20.0, world={"clutter": [
        {"position": [0.9, 0.9], "heading": 0.0, "marker": True}]})
    runs = _both(sc)
    for key, ref in runs["reference"].items():
        np.testing.assert_array_equal(runs["team"][key], ref, err_msg=key)


def test_a_silent_target_runs_on_the_batched_team_or_the_reference() -> None:
    sc = load_scenario("noncooperating")
    ids = [r.id for r in sc.robots]
    team = make_localization("laser", sc, ids, np.random.default_rng(0), "team")
    reference = make_localization("laser", sc, ids, np.random.default_rng(0), "reference")
    assert type(team) is TeamLocalization and type(reference) is LaserLocalization


def test_an_agent_for_a_silent_target_is_refused_in_one_line() -> None:
    """Driven agent by agent it would never localize (no target talks): refused."""
    with pytest.raises(ec.ConfigError) as err:
        ec.Agent.from_scenario(load_scenario("noncooperating"), 1)
    text = str(err.value)
    assert "\n" not in text and text.startswith("agent 1: a silent target")


def test_an_unknown_onboard_is_a_config_error() -> None:
    sc = load_scenario("paper-fig4")
    with pytest.raises(ec.ConfigError, match="unknown onboard 'fast'"):
        make_localization("laser", sc, [1], np.random.default_rng(0), "fast")


def test_agents_share_no_mutable_state() -> None:
    _, agents = _hand_loop(_three_robots(5.0))
    seen: dict[int, int] = {}
    for a in agents:
        for name, value in [*vars(a).items(), *vars(a.localizer).items()]:
            if isinstance(value, dict | list | set):
                assert seen.setdefault(id(value), a.id) == a.id, f"{name} shared"


def test_messages_are_frozen() -> None:
    sc = _three_robots(1.0)
    agent = ec.Agent.from_scenario(sc, 1)
    msg = agent.sense(0.0, None, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        msg.scan = 3  # type: ignore[misc]
    assert msg.sender == 1 and msg.scan == -1 and agent.plan([msg]) is None
    assert agent.act([]) == ec.Command(0.0, 0.0)  # no belief: it stands still


def test_bad_readings_are_one_config_error_naming_every_problem() -> None:
    agent = ec.Agent.from_scenario(_three_robots(1.0), 2)
    with pytest.raises(ec.ConfigError) as err:
        agent.sense(float("nan"), np.zeros(5), (0.0, np.inf))
    text = str(err.value)
    assert "\n" not in text and text.startswith("carrier 2: ")
    assert "t must be a finite number" in text and "odometry must be 3 finite" in text
    assert "scan must be 683 ranges, got shape (5,)" in text
    agent.sense(0.0, np.full(683, np.inf))
    with pytest.raises(ec.ConfigError, match=r"not newer than the last one \(index 0\)"):
        agent.sense(0.0, np.full(683, np.inf))
    with pytest.raises(ec.ConfigError, match="the inbox must hold Broadcast messages, got str"):
        agent.plan(["hello"])
    with pytest.raises(ec.ConfigError, match="phases must hold PhaseMessage messages"):
        agent.act([3.0])


@pytest.mark.slow
def test_agents_stepped_over_a_one_round_radio_localize_and_close_in() -> None:
    """``Agent.step``: each robot acts on its teammates' messages of the last period
    (not the simulation's radio, so no equality): they still localize and reach the
    circle."""
    sc = _three_robots(60.0)
    world = ec.SensorWorld(sc)
    agents = [ec.Agent.from_scenario(sc, r.id) for r in sc.robots]
    target = ec.Carrier.from_scenario(sc, ec.TARGET)
    pose = np.array([r.pose for r in sc.robots])
    start = pose.copy()
    still = np.array([*sc.target.position, 0.0])
    odometry = [None] * 4
    inbox: list[ec.Message] = []
    for k in range(int(round(sc.duration / sc.dt))):
        t = k * sc.dt
        carriers = np.vstack([pose, still])
        scans = world.scans(k, carriers)
        row = [None if scans is None else scans[n] for n in range(4)]
        out = [a.step(t, row[n], odometry[n], inbox) for n, a in enumerate(agents)]
        inbox = [m for _, m in out] + [ec.Message(ec.TARGET,
                                                  target.sense(t, row[3], odometry[3]), None)]
        moved = ec.unicycle_step(pose, np.array([c.v for c, _ in out]),
                                 np.array([c.omega for c, _ in out]), sc.dt)
        odometry = list(world.odometry(carriers, np.vstack([moved, still])))
        pose = moved
    rho = np.hypot(*(pose[:, :2] - still[:2]).T)
    est = np.array([a.belief for a in agents])
    assert np.all(np.abs(np.hypot(est[:, 0], est[:, 1]) - rho) < 0.05)
    before = np.abs(np.hypot(*(start[:, :2] - still[:2]).T) - sc.planner.R)
    assert np.all(before > 0.04)  # they started off the circle (0.04-0.26 m) ...
    assert np.all(np.abs(rho - sc.planner.R) < 0.02)  # ... and are on it (2-3 mm measured)


def test_a_bad_message_in_step_changes_nothing() -> None:
    agent = ec.Agent.from_scenario(_three_robots(1.0), 1)
    bad = ec.Message(2, "not a broadcast", None)  # type: ignore[arg-type]
    with pytest.raises(ec.ConfigError, match="the inbox must hold Broadcast messages"):
        agent.step(0.0, np.full(683, np.inf), (0.1, 0.0, 0.0), [bad])
    assert agent.last_scan == -1 and agent.partial is None  # nothing was read
