"""The compiled control period (encircle_core.kernel.period) against the numpy reference
period, both run by the one simulation loop: every run.npz array to 1e-9 (and the same NaN
pattern, shapes, dtypes and events), over the built-in scenarios and variants of them
(Versions 2 and 3, n = 1, 2, a radio that splits the team, radio loss and delay, per-robot
gains, a join at a new pose), plus a property test over gains and initial poses, and the
period alone against ``control_step`` at random states."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import encircle_core.kernel.period as kernel_period
from encircle_core.errors import ConfigError, SimulationError
from encircle_core.sim.scenario import load_scenario, scenario_from_dict
from encircle_core.sim.simulate import simulate

TOL = 1e-9


def variant(name: str, **changes) -> object:
    """A built-in scenario with top-level keys and ``planner``/``radio`` entries changed."""
    data = load_scenario(name).model_dump()
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return scenario_from_dict(data, name)


def assert_same_run(scenario, T: float, localization: str = "ideal") -> dict:
    """Run both backends and compare every array; return the reference arrays."""
    ref = simulate(scenario, duration=T, localization=localization, backend="reference")
    run = simulate(scenario, duration=T, localization=localization, backend="compiled")
    arrays = run.arrays
    assert run.events == ref.events
    assert set(arrays) == set(ref.arrays)
    for key, want in ref.arrays.items():
        got = arrays[key]
        assert got.shape == want.shape and got.dtype == want.dtype, key
        if want.dtype.kind == "f":
            assert np.array_equal(np.isnan(got), np.isnan(want)), key
            diff = np.abs(np.nan_to_num(got) - np.nan_to_num(want))
            assert diff.max(initial=0.0) <= TOL, (key, diff.max())
        else:
            assert np.array_equal(got, want), key
    return ref.arrays


@pytest.mark.slow
def test_paper_fig4_whole_run_agrees():
    sc = load_scenario("paper-fig4")
    ref = assert_same_run(sc, sc.duration)
    assert ref["active"][-1].sum() == 2  # the run went through the join and both kidnaps


def test_paper_fig3_reference_only_agrees():
    sc = load_scenario("paper-fig3")
    assert sc.reference_only
    assert_same_run(sc, sc.duration)


@pytest.mark.slow
def test_paper_fig6_moving_target_agrees():
    sc = load_scenario("paper-fig6")
    ref = assert_same_run(sc, 150.0)
    assert np.ptp(ref["target"][:, 0]) > 0.1  # the target did move


@pytest.mark.slow
def test_version2_agrees():
    sc = variant("paper-fig4", planner={"version": 2, "Omega": None, "s": 60.0})
    assert_same_run(sc, 260.0)


@pytest.mark.slow
def test_version3_agrees():
    sc = variant("paper-fig4", planner={"version": 3, "Omega": None, "K_Omega": 0.02,
                                        "xi": {1: 0.06}})
    assert_same_run(sc, 260.0)


@pytest.mark.parametrize("n", [1, 2])
def test_small_teams_agree(n):
    data = load_scenario("paper-fig4").model_dump()
    data["robots"] = [{**r, "active": True} for r in data["robots"][:n]]
    data["events"] = []
    assert_same_run(scenario_from_dict(data), 120.0)


@pytest.mark.slow
@pytest.mark.parametrize("multihop", [True, False])
def test_radio_that_splits_the_team_agrees(multihop):
    # 1.5 m: the three robots start 1.9-2.1 m apart, each alone on its ring (n = 1), and
    # form one ring as they close in on the 0.5 m circle
    sc = variant("paper-fig4", radio={"range": 1.5, "multihop": multihop})
    arrays = assert_same_run(sc, 260.0)
    whole = assert_same_run(variant("paper-fig4"), 20.0)
    assert np.nanmax(np.abs(arrays["cmd"][:200] - whole["cmd"][:200])) > 1e-3  # the split mattered


def test_robot_on_the_target_stops_both_backends():
    # references placed on a radius of 1e-10 m: the robot reaches the target's position
    sc = variant("paper-fig3", planner={"R": 1e-10, "K_rho": 10.0}, duration=5.0)
    for backend in ("reference", "compiled"):
        with pytest.raises(SimulationError, match="reached the target"):
            simulate(sc, localization="ideal", backend=backend)


def test_the_compiled_block_stops_where_a_robot_reaches_the_target(monkeypatch):
    from encircle_core.kernel.control import pack_params

    sc = load_scenario("paper-fig4")
    params = pack_params(sc.planner.gains, sc.tracker.gains, sc.robot.params, 0.05, 1)

    def run(pose, target):
        out = (np.empty((3, 1, 3)), np.empty((3, 1, 3)), np.empty((3, 1, 2)),
               np.empty((3, 1, 2)), np.empty((3, 1)))
        state = [np.array([1.0]), np.array([0.0]), np.array([0.0]), np.array([0.1])]
        return kernel_period.advance(pose, np.array([0]), *state, np.zeros(1), params, 3.0,
                                     True, target, True, *out)

    moved = np.array([[1.0, 0.0, 0.0]])
    assert run(moved, np.zeros((2, 2))) == -1  # where the robot is after two steps
    target = np.array([[0.0, 0.0], [0.0, 0.0], moved[0, :2]])  # the target walks onto it
    assert run(np.array([[1.0, 0.0, 0.0]]), target) == 2
    monkeypatch.setattr(kernel_period, "advance", lambda *args: 3)
    with pytest.raises(SimulationError, match=r"^t=0.15 s: a robot reached the target"):
        simulate(sc, duration=1.0, localization="ideal")


def test_cli_reports_a_stopped_run_in_one_line(tmp_path, capsys):
    import yaml

    from analysis.cli import main

    sc = variant("paper-fig3", planner={"R": 1e-10, "K_rho": 10.0}, duration=5.0)
    path = tmp_path / "onto-target.yaml"
    path.write_text(yaml.safe_dump(sc.model_dump()))
    assert main(["simulate", str(path), "--localization", "ideal",
                 "--out", str(tmp_path / "run")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "reached the target" in err[0]


def test_unknown_backend_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown backend 'fortran'"):
        simulate(load_scenario("paper-fig4"), backend="fortran")


def test_the_old_engine_word_warns_and_maps_to_the_backend():
    sc = load_scenario("paper-fig4")
    with pytest.warns(DeprecationWarning, match="engine='numpy' is backend='reference'"):
        a = simulate(sc, duration=5.0, localization="ideal", engine="numpy")
    b = simulate(sc, duration=5.0, localization="ideal", backend="reference")
    assert np.array_equal(a.arrays["pose"], b.arrays["pose"], equal_nan=True)
    with pytest.warns(DeprecationWarning), pytest.raises(ConfigError, match="unknown backend"):
        simulate(sc, duration=5.0, engine="fortran")


@pytest.mark.slow
def test_ideal_runs_hand_the_stretches_between_events_to_the_compiled_block(monkeypatch):
    calls = []
    real = kernel_period.advance

    def spy(*args):
        calls.append(len(args[10]))  # the target path: one row per step of the block
        return real(*args)

    monkeypatch.setattr(kernel_period, "advance", spy)
    sc = load_scenario("paper-fig4")
    a = simulate(sc, duration=250.0, localization="ideal")
    # the join at 200 s splits the run: steps 0..3999 and 4000..5000 (the last one still)
    assert calls == [4000, 1001]
    b = simulate(sc, duration=250.0, localization="ideal", backend="reference")
    assert calls == [4000, 1001]
    assert np.allclose(a.arrays["pose"], b.arrays["pose"], atol=TOL, rtol=0, equal_nan=True)
    assert a.events == b.events and a.metrics.keys() == b.metrics.keys()


def test_the_compiled_period_is_the_reference_period_at_random_states():
    from encircle_core.control.controller import ControllerState, control_step
    from encircle_core.control.exosystems import PlannerGains
    from encircle_core.control.ordering import ring_neighbours
    from encircle_core.kernel.control import pack_params

    rng = np.random.default_rng(7)
    sc = load_scenario("paper-fig4")
    for version, extra in ((1, {"Omega": 0.06}), (2, {"s": 40.0}), (3, {"K_Omega": 0.03})):
        n = 6
        gains = PlannerGains(version=version, R=0.5, K_rho=0.1, K_phi=0.1, **extra).per_robot(
            K_rho=rng.uniform(0.05, 0.5, n), K_phi=rng.uniform(0.05, 0.5, n))
        state = ControllerState(rng.uniform(0.3, 2.0, n), rng.uniform(-7, 7, n),
                                rng.uniform(-0.1, 0.1, n), rng.uniform(0.01, 0.3, n))
        pose = np.column_stack([rng.uniform(-2, 2, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        nb = ring_neighbours(state.phi_r)
        forcing = rng.uniform(-0.1, 0.1, n)
        params = pack_params(gains, sc.tracker.gains, sc.robot.params, 0.05, n)
        for heard in (None, (rng.uniform(-0.2, 0.2, n), rng.uniform(-0.2, 0.2, n))):
            want = control_step(state, pose, nb, forcing, gains, sc.tracker.gains,
                                sc.robot.params, 0.05, heard)
            got = kernel_period.control_step_compiled(state, pose, nb, forcing, params, heard)
            for w, g in zip(want, got, strict=True):
                assert np.allclose(np.asarray(w), np.asarray(g), atol=1e-12, rtol=0), version


@pytest.mark.parametrize("spread", [0.5, 4.0])
@pytest.mark.parametrize("multihop", [True, False])
def test_ring_and_period_in_one_call_is_the_period_on_the_disc_ring(spread, multihop):
    # the loop's step with the ideal radio: the ring from the disc, then the period, bit
    # for bit (spread 0.5: everyone within range; 4.0: the disc splits the team)
    from encircle_core.control.controller import ControllerState
    from encircle_core.control.exosystems import PlannerGains
    from encircle_core.kernel.control import pack_params
    from encircle_core.sim.radio_ideal import radio_neighbours

    rng = np.random.default_rng(11)
    sc = load_scenario("paper-fig4")
    n = 7
    gains = PlannerGains(version=1, R=0.5, K_rho=0.1, K_phi=0.1, Omega=0.06)
    params = pack_params(gains, sc.tracker.gains, sc.robot.params, 0.05, n)
    split = 0
    for _ in range(20):
        state = ControllerState(rng.uniform(0.3, 2.0, n), rng.uniform(-7, 7, n),
                                rng.uniform(-0.1, 0.1, n), rng.uniform(0.01, 0.3, n))
        pose = np.column_stack([rng.uniform(-2, 2, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        world = rng.uniform(-spread, spread, (n, 2))
        forcing = rng.uniform(-0.1, 0.1, n)
        nb = radio_neighbours(state.phi_r, world, 3.0, multihop)
        split += bool((nb.gap_ahead == 2 * np.pi).any())
        want = kernel_period.control_step_compiled(state, pose, nb, forcing, params)
        got = kernel_period.ring_step_compiled(state, pose, world, 3.0, multihop, forcing,
                                               params)
        for w, g in zip(want, got, strict=True):
            assert np.array_equal(np.asarray(w), np.asarray(g))
    assert (split > 0) == (spread > 1.0)  # the wide layouts left robots alone


angle = st.floats(-np.pi, np.pi)


@pytest.mark.slow
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(K_rho=st.floats(0.02, 0.5), K_phi=st.floats(0.02, 0.8), Omega=st.floats(-0.3, 0.3),
       Kp=st.floats(0.3, 3.0), Kd=st.floats(0.5, 4.0), version=st.sampled_from([1, 2, 3]),
       radii=st.lists(st.floats(0.4, 2.5), min_size=3, max_size=3),
       phases=st.lists(angle, min_size=3, max_size=3),
       headings=st.lists(angle, min_size=3, max_size=3))
def test_property_gains_and_poses(K_rho, K_phi, Omega, Kp, Kd, version, radii, phases,
                                  headings):
    xy = [(r * np.cos(a), r * np.sin(a)) for r, a in zip(radii, phases, strict=True)]
    if min(np.hypot(p[0] - q[0], p[1] - q[1]) for k, p in enumerate(xy) for q in xy[k + 1:]) \
            < 0.2 or abs(Omega) < 0.01:
        return  # robots on each other, or a standing reference: not a valid scenario
    planner = {"version": version, "R": 0.5, "K_rho": K_rho, "K_phi": K_phi, "Omega": None}
    planner.update({1: {"Omega": Omega}, 2: {"s": 2 * np.pi / abs(Omega) / 3},
                    3: {"K_Omega": 0.5 * K_phi, "xi": {1: Omega}}}[version])
    robots = [{"id": k + 1, "pose": [float(x), float(y), float(h)], "active": True}
              for k, ((x, y), h) in enumerate(zip(xy, headings, strict=True))]
    sc = variant("paper-fig4", planner=planner, tracker={"Kp": Kp, "Kd": Kd}, robots=robots,
                 events=[], record_every=5)
    assert_same_run(sc, 60.0)


def _with_robot_gains_and_a_moved_join():
    data = load_scenario("paper-fig4").model_dump()
    data["robots"][0]["planner"] = {"K_phi": 0.15, "Omega": 0.065}
    data["events"][0]["pose"] = [0.2, 1.4, 0.3]
    return scenario_from_dict(data, "per-robot")


@pytest.mark.parametrize("case", ["lossy radio", "per-robot gains and a moved join"])
@pytest.mark.slow
def test_scenarios_the_old_kernel_refused_run_compiled_and_agree(case, monkeypatch):
    base = load_scenario("paper-fig4")
    if case == "lossy radio":
        sc = base.replace(radio={"loss": 0.3, "delay": 0.2})
    else:
        sc = _with_robot_gains_and_a_moved_join()
    calls = {"period": 0, "block": 0}
    for name, key in (("control_step_compiled", "period"), ("advance", "block")):
        real = getattr(kernel_period, name)
        monkeypatch.setattr(kernel_period, name,
                            lambda *a, _real=real, _key=key: calls.update(
                                {_key: calls[_key] + 1}) or _real(*a))
    ref = assert_same_run(sc, 260.0)
    # compiled: period by period with the lossy radio, in blocks between events otherwise
    assert calls["period" if case == "lossy radio" else "block"] > 0
    plain = simulate(base, duration=260.0, localization="ideal").arrays
    assert np.nanmax(np.abs(ref["cmd"] - plain["cmd"])) > 1e-3  # the difference mattered


def test_the_laser_loop_agrees_across_backends():
    assert_same_run(load_scenario("paper-fig4"), 20.0, localization="laser")


def test_phases_a_rounding_apart_give_one_ring_in_both_backends():
    # phases 0, 1e-138, 0: per-robot gaps round to 0 and 2 pi, and a per-robot ring from a
    # hearing matrix is not one cycle; both loops take the ring from one sort (found by
    # hypothesis, K_rho = K_phi = 0.5, Omega = 0.25, Kp = Kd = 1)
    xy = [(1.0, 0.0), (2.0 * np.cos(1.12e-138), 2.0 * np.sin(1.12e-138)), (0.5, 0.0)]
    robots = [{"id": k + 1, "pose": [x, y, 0.0], "active": True} for k, (x, y) in enumerate(xy)]
    sc = variant("paper-fig4", planner={"version": 1, "R": 0.5, "K_rho": 0.5, "K_phi": 0.5,
                                        "Omega": 0.25},
                 tracker={"Kp": 1.0, "Kd": 1.0}, robots=robots, events=[], record_every=5)
    assert_same_run(sc, 60.0)


def test_the_compiled_polar_state_is_polar_of_pose():
    # the beliefs' (rho, gamma, phi) in the laser loop, NaN rows (no belief yet) kept; to
    # 1e-12, as atan2 and hypot may come from another library than numpy's
    from encircle_core.control.geometry import polar_of_pose
    from encircle_core.kernel.control import polar_of_pose_compiled

    rng = np.random.default_rng(5)
    pose = np.column_stack([rng.normal(0, 1.5, (500, 2)), rng.uniform(-7, 7, 500)])
    pose[::9] = np.nan
    pose[1] = [0.0, 0.0, np.pi]  # at the target, and theta on the wrap
    want, got = polar_of_pose(pose), polar_of_pose_compiled(pose)
    assert np.array_equal(np.isnan(want), np.isnan(got)) and np.isnan(got).any()
    assert np.allclose(want, got, atol=1e-12, rtol=0, equal_nan=True)
    assert polar_of_pose_compiled(np.zeros((0, 3))).shape == (0, 3)


def test_the_compiled_motion_is_the_unicycle_step():
    # the laser loop's motion with the compiled backend, omega = 0 and v = 0 included
    from encircle_core.control.unicycle import unicycle_step
    from encircle_core.kernel.control import unicycle_step_compiled

    rng = np.random.default_rng(8)
    pose = np.column_stack([rng.normal(0, 2, (400, 2)), rng.uniform(-np.pi, np.pi, 400)])
    v, omega = rng.uniform(-0.3, 0.3, 400), rng.uniform(-2, 2, 400)
    omega[::5], v[::7] = 0.0, 0.0
    want, got = unicycle_step(pose, v, omega, 0.05), unicycle_step_compiled(pose, v, omega, 0.05)
    assert np.allclose(want, got, atol=1e-12, rtol=0)
    assert not np.allclose(got, pose, atol=1e-6)  # they moved
