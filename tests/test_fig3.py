"""Fig. 3: reference trajectories of the flow of (2),(3) for 6 robots from a generic
start reach the regular formation on the circle quickly; `reference_only` needs no
sensing, so the defaults (the laser) draw it too."""

import json

import numpy as np
import pytest

from analysis.cli import main
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import run_strategy, simulate
from encircle_core.sim.strategies import make_localization


def test_fig3_reference_trajectories():
    sc = load_scenario("paper-fig3")
    run = simulate(sc, localization="ideal")
    a = run.arrays
    # the robots ride their references exactly
    rel = a["pose"][..., :2] - a["target"][:, None, :]
    assert np.allclose(np.hypot(rel[..., 0], rel[..., 1]), a["ref"][..., 0], atol=1e-9)
    w = run.metrics["windows"][-1]
    assert w["n"] == 6
    assert w["target_distance_max_rel_err"] < 0.02
    assert w["consecutive_distance_max_rel_err"] < 0.02
    # the initial phase order is kept all along (Version 1)
    phase = np.arctan2(rel[..., 1], rel[..., 0])
    order = [tuple(np.roll(np.argsort(np.mod(p, 2 * np.pi)),
                           -int(np.argmin(np.argsort(np.mod(p, 2 * np.pi)))))) for p in phase]
    assert len(set(order)) == 1


def test_reference_only_needs_no_sensing_in_the_laser_mode():
    sc = load_scenario("paper-fig3")
    laser = simulate(sc, localization="laser")
    ideal = simulate(sc, localization="ideal")
    assert laser.localization == "ideal"
    for key in ideal.arrays:
        assert np.array_equal(laser.arrays[key], ideal.arrays[key], equal_nan=True), key
    # every robot moves from the first step on, though all start beyond the laser's 2 m
    start = np.hypot(*sc.robots[0].pose[:2])
    assert start > 2.0 and np.all(np.isfinite(laser.arrays["est_polar"][0, :, 0]))
    assert laser.verdict["pass"]


def test_a_laser_strategy_is_refused_for_reference_only_in_one_line():
    sc = load_scenario("paper-fig3")
    rng = np.random.default_rng(0)
    loc = make_localization("laser", sc, [r.id for r in sc.robots], rng)
    with pytest.raises(ConfigError, match="reference_only") as exc:
        run_strategy(sc, loc, rng)
    assert "\n" not in str(exc.value)


@pytest.mark.slow
def test_simulate_paper_fig3_with_the_defaults_draws_fig3(tmp_path, capsys):
    assert main(["simulate", "paper-fig3", "--plot", "--check", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr()
    assert "reference_only" in out.err and "PASS t 30-60 s, n=6" in out.out
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["verdict"]["pass"] and info["localization"] == "ideal"
    from encircle_core.sim.runfile import read_run

    arrays, _ = read_run(tmp_path)
    moved = np.hypot(*(arrays["pose"][-1, :, :2] - arrays["pose"][0, :, :2]).T)
    assert np.all(moved > 0.5)  # six trajectories, not six dots
    png = (tmp_path / "trajectories.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
