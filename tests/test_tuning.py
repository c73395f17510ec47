"""The tuning notebook's scenario builder and update (analysis.tuning)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import encircle_core as ec
from analysis.tuning import scenario_from_sliders, steady_state_rows, tune_update


@pytest.mark.parametrize("version", [1, 2, 3])
def test_sliders_build_n_robots_of_any_version(version: int) -> None:
    sc = scenario_from_sliders(version=version, n=5, R=0.4, K_phi=0.3, Omega=0.05, s=7.0,
                               K_Omega=0.01, dt=0.04, duration=50.0)
    p = sc.planner
    assert p.version == version and len(sc.robots) == 5 and not sc.events
    assert (p.Omega is not None, p.s is not None, p.K_Omega is not None) == \
        (version == 1, version == 2, version == 3)
    assert (bool(p.forcing), sc.dt, sc.duration, p.R) == (version == 3, 0.04, 50.0, 0.4)
    if version == 3:
        assert set(p.forcing) == {r.id for r in sc.robots} and set(p.forcing.values()) == {0.05}
    xy = np.array([r.pose[:2] for r in sc.robots])
    rho = np.hypot(xy[:, 0], xy[:, 1])
    assert np.all((rho >= 1.5 * 0.4) & (rho <= 3 * 0.4))
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)[np.triu_indices(5, 1)]
    assert d.min() >= sc.robot.body_diameter


def test_sliders_are_deterministic_in_the_seed() -> None:
    a, b = scenario_from_sliders(n=4, seed=3), scenario_from_sliders(n=4, seed=3)
    c = scenario_from_sliders(n=4, seed=4)
    assert a == b and a.robots != c.robots


@pytest.mark.parametrize("bad, word", [({"K_phi": -1.0}, "K_phi"), ({"n": 0}, "n must"),
                                       ({"version": 4}, "version"), ({"R": math.nan}, "R"),
                                       ({"Kd": 0.0}, "Kd"), ({"n": 60, "R": 0.1}, "place")])
def test_sliders_reject_bad_values_in_one_line(bad: dict, word: str) -> None:
    with pytest.raises(ec.ConfigError) as exc:
        scenario_from_sliders(**bad)
    assert word in str(exc.value) and "\n" not in str(exc.value)


def test_sliders_over_a_scenario_keep_its_robots_and_events() -> None:
    base = ec.load_scenario("paper-fig4")
    sc = scenario_from_sliders(version=2, n=None, s=12.0, K_phi=0.2, base=base)
    assert sc.robots == base.robots and sc.events == base.events
    assert (sc.planner.version, sc.planner.s, sc.planner.Omega) == (2, 12.0, None)
    with pytest.raises(ec.ConfigError, match="n is set by the base"):
        scenario_from_sliders(n=3, base=base)


def test_tune_update_reports_what_the_notebook_shows() -> None:
    sc = scenario_from_sliders(version=2, n=3, s=12.0, K_phi=0.2, duration=60.0)
    res = tune_update(sc)
    assert res.run.scenario.duration == 60.0 and res.noise is None
    assert 0 < res.peak_wheel_speed <= res.wheel_limit + 1e-12
    assert 0 <= res.saturated_fraction <= 1
    assert res.spectrum is not None and res.spectrum.n == 3
    assert res.spectrum.exact_rate == pytest.approx(0.2 * 1.5)
    speed = [r for r in res.rows if r[2].startswith("angular")]
    assert speed and speed[0][3] == pytest.approx(2 * np.pi / (3 * 12.0))
    assert speed[0][4] == pytest.approx(speed[0][3], rel=1e-3)
    with pytest.raises(ec.ConfigError, match="noise"):
        tune_update(sc, noise=-1.0)


def test_steady_state_rows_follow_the_metrics() -> None:
    run = ec.simulate(scenario_from_sliders(n=3, duration=40.0), localization="ideal")
    rows = steady_state_rows(run)
    w = run.metrics["windows"][-1]
    assert [r[2] for r in rows] == ["consecutive distance [m]", "distance to target [m]",
                                    "angular speed [rad/s]"]
    assert rows[1][5] == w["target_distance_max_rel_err"] and rows[0][3] == pytest.approx(
        2 * 0.5 * np.sin(np.pi / 3))


def test_steady_state_means_are_those_of_the_whole_series() -> None:
    from encircle_core.sim.metrics import formation_series

    run = ec.simulate(ec.load_scenario("paper-fig4"), duration=240.0,
                      localization="ideal")
    a = run.arrays
    s = formation_series(a["t"], a["pose"], a["active"], a["target"])
    keys = {"consecutive distance [m]": "gap_dist", "distance to target [m]": "rho",
            "angular speed [rad/s]": "phase_rate"}
    rows = steady_state_rows(run)
    windows = run.metrics["windows"]
    assert len(rows) == 6 and [w["n"] for w in windows] == [3, 4]  # the join at 200 s
    for k, r in enumerate(rows):
        w = windows[k // 3]
        ks = np.flatnonzero((a["t"] >= w["start"] - 1e-9) & (a["t"] <= w["end"] + 1e-9))
        want = np.nanmean(s[keys[r[2]]][ks][:, a["active"][ks[-1]]])
        assert r[4] == pytest.approx(want, rel=1e-12, abs=1e-15)


def test_slider_defaults_are_the_builder_defaults() -> None:
    import inspect

    from analysis.tuning import DEFAULTS

    sig = inspect.signature(scenario_from_sliders).parameters
    assert DEFAULTS == {k: sig[k].default for k in DEFAULTS}
    assert scenario_from_sliders() == scenario_from_sliders(**DEFAULTS)


@pytest.mark.parametrize("version, own", [(1, "Omega"), (2, "s"), (3, "K_Omega")])
def test_gains_of_a_scenario_are_its_versions_gains_and_rebuild_it(version: int,
                                                                    own: str) -> None:
    from analysis.tuning import gains_of, slider_values_of

    sc = scenario_from_sliders(version=version, n=4, K_phi=0.3, s=7.0, K_Omega=0.01,
                               xi_min=0.004, duration=50.0)
    gains = gains_of(sc)
    assert set(gains) == {"K_rho", "K_phi", own, "Kp", "Kd", "xi_min"}
    assert gains["K_phi"] == 0.3 and gains["xi_min"] == 0.004
    assert sc.with_gains(**gains) == sc  # what simulate --gains does with the file
    again = scenario_from_sliders(**slider_values_of(sc), n=4)
    assert gains_of(again) == gains and (again.dt, again.duration) == (sc.dt, 50.0)


def test_an_exported_gains_file_reads_back(tmp_path) -> None:
    from analysis.design.gainsfile import load_gains, save_gains
    from analysis.tuning import gains_file_content, gains_of

    sc = scenario_from_sliders(version=2, n=3, s=9.0)
    content = gains_file_content(sc)
    save_gains(tmp_path / "g.json", content)
    assert load_gains(tmp_path / "g.json") == gains_of(sc)
    assert content["tuned"] == {"scenario": sc.name, "version": 2, "R": 0.5, "dt": 0.05,
                                "duration": 200.0}


def test_gains_file_values_select_the_version_they_belong_to() -> None:
    from analysis.tuning import slider_values_from_gains

    assert slider_values_from_gains({"K_phi": 0.2}, 3) == {"version": 3, "K_phi": 0.2}
    assert slider_values_from_gains({"s": 9.0}, 1)["version"] == 2
    assert slider_values_from_gains({"Omega": 0.1}, 3)["version"] == 1
    with pytest.raises(ec.ConfigError, match="Omega, s belong to different") as exc:
        slider_values_from_gains({"Omega": 0.1, "s": 9.0}, 1)
    assert "\n" not in str(exc.value)
