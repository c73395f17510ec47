"""The compiled ideal-localization loop (encircle_core.kernel) against the numpy reference
loop: every run.npz array to 1e-9 (and the same NaN pattern, shapes, dtypes and events),
over the built-in scenarios and variants of them (Versions 2 and 3, n = 1, 2, a radio that
splits the team), plus a property test over gains and initial poses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from encircle_core.errors import ConfigError, SimulationError
from encircle_core.kernel import run_ideal_compiled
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


def assert_same_run(scenario, T: float) -> dict:
    """Run both loops and compare every array; return the reference arrays."""
    ref = simulate(scenario, duration=T, localization="ideal", engine="numpy")
    arrays, happened = run_ideal_compiled(scenario, T)
    assert happened == ref.events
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


def test_robot_on_the_target_stops_both_loops():
    # references placed on a radius of 1e-10 m: the robot reaches the target's position
    sc = variant("paper-fig3", planner={"R": 1e-10, "K_rho": 10.0}, duration=5.0)
    for engine in ("numpy", "compiled"):
        with pytest.raises(SimulationError, match="reached the target"):
            simulate(sc, localization="ideal", engine=engine)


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


def test_unknown_engine_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown engine 'fortran'"):
        simulate(load_scenario("paper-fig4"), engine="fortran")


def test_simulate_defaults_to_the_compiled_engine(monkeypatch):
    import encircle_core.kernel as kernel

    calls = []

    def spy(scenario, T):
        calls.append(T)
        return run_ideal_compiled(scenario, T)

    monkeypatch.setattr(kernel, "run_ideal_compiled", spy)
    sc = load_scenario("paper-fig4")
    a = simulate(sc, duration=30.0, localization="ideal")
    assert calls == [30.0]
    b = simulate(sc, duration=30.0, localization="ideal", engine="numpy")
    assert calls == [30.0]
    assert np.allclose(a.arrays["pose"], b.arrays["pose"], atol=TOL, rtol=0, equal_nan=True)
    assert a.events == b.events and a.metrics.keys() == b.metrics.keys()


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


def test_auto_engine_runs_the_loop_where_the_kernel_lacks_the_radio(monkeypatch):
    import encircle_core.kernel as kernel

    calls = []
    monkeypatch.setattr(kernel, "run_ideal_compiled",
                        lambda sc, T: calls.append(T) or run_ideal_compiled(sc, T))
    base = load_scenario("paper-fig4")
    lossy = base.replace(radio={**base.radio.model_dump(), "loss": 0.3, "delay": 0.2})
    run = simulate(lossy, duration=20.0, localization="ideal")
    assert calls == [] and run.localization == "ideal"
    with pytest.raises(ConfigError, match="does not model radio loss or delay"):
        simulate(lossy, duration=20.0, localization="ideal", engine="compiled")
    with pytest.raises(ConfigError, match="ideal localization only"):
        simulate(base, duration=1.0, localization="laser", engine="compiled")


def test_phases_a_rounding_apart_give_one_ring_in_both_engines():
    # phases 0, 1e-138, 0: per-robot gaps round to 0 and 2 pi, and a per-robot ring from a
    # hearing matrix is not one cycle; both loops take the ring from one sort (found by
    # hypothesis, K_rho = K_phi = 0.5, Omega = 0.25, Kp = Kd = 1)
    xy = [(1.0, 0.0), (2.0 * np.cos(1.12e-138), 2.0 * np.sin(1.12e-138)), (0.5, 0.0)]
    robots = [{"id": k + 1, "pose": [x, y, 0.0], "active": True} for k, (x, y) in enumerate(xy)]
    sc = variant("paper-fig4", planner={"version": 1, "R": 0.5, "K_rho": 0.5, "K_phi": 0.5,
                                        "Omega": 0.25},
                 tracker={"Kp": 1.0, "Kd": 1.0}, robots=robots, events=[], record_every=5)
    assert_same_run(sc, 60.0)
