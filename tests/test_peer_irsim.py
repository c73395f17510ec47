"""The IR-SIM peer: our agents on IR-SIM's diff-drive robots and lidar (analysis/peers)."""

from __future__ import annotations

import numpy as np
import pytest

import encircle_core as ec
from analysis.peers.irsim import prepare_irsim, run_irsim, run_prepared, without_events
from encircle_core.control.geometry import polar_of_pose, wrap_angle
from encircle_core.localization.se2 import inverse, transform
from encircle_core.sim.agent import TARGET


class _Tap:
    """Keeps the last ranges the agents read (the :class:`SensorTap` seam)."""

    def __init__(self) -> None:
        self.ranges: np.ndarray | None = None
        self.count = 0

    def odometry(self, carriers, readings) -> None:
        pass

    def scans(self, carriers, ranges) -> None:
        self.ranges = np.array(ranges)
        self.count += 1

    def left(self, rid) -> None:
        pass


@pytest.fixture(scope="module")
def short_run():
    """paper-fig4 without events, 30 s, kept with its IR-SIM world."""
    peer = prepare_irsim(without_events(ec.load_scenario("paper-fig4")), duration=30.0)
    tap = _Tap()
    peer.localization.agents.tap = tap
    start = peer.world.poses().copy()
    run = run_prepared(peer)
    return peer, tap, start, run


@pytest.mark.slow
def test_irsim_lidar_ranges_are_what_our_detector_reads(short_run):
    peer, tap, _, _ = short_run
    assert tap.count == 301  # 10 Hz over 30 s, the first scan at t = 0
    for row, lidar in zip(tap.ranges, peer.world.lidars, strict=True):
        scan = lidar.get_scan()
        ok = np.asarray(scan["valid"])
        assert ok.sum() > 0
        np.testing.assert_array_equal(row[ok], scan["ranges"][ok])
        assert np.all(~np.isfinite(row[~ok]))


def test_our_detector_finds_the_irsim_markers_where_they_are(short_run):
    peer, _, _, run = short_run
    agents = peer.localization.agents
    poses = peer.world.poses()
    centres = agents.params.marker.centres(poses)
    carriers = [r.id for r in peer.scenario.robots] + [TARGET]
    found = 0
    for row, rid in enumerate(carriers):
        carrier = agents.carriers[rid]  # each carrier's own software and scans
        det = carrier.detections[carrier.last_scan]
        others = np.delete(centres, row, axis=0)
        seen = transform(inverse(poses[row]), others)  # the others' markers in rid's frame
        for p in det.points:
            assert np.min(np.linalg.norm(seen - p, axis=1)) < 0.03
        found += len(det.points)
    assert found >= 4


def test_our_commands_move_the_irsim_robots(short_run):
    peer, _, start, run = short_run
    pose = run.arrays["pose"]
    np.testing.assert_array_equal(pose[-1], peer.world.poses()[:3])
    np.testing.assert_array_equal(pose[0], start[:3])
    travelled = np.linalg.norm(np.diff(pose[:, :, :2], axis=0), axis=-1).sum(axis=0)
    assert np.all(travelled > 0.3)
    cmd = run.arrays["cmd"]
    b = peer.scenario.robot.params.wheel_base
    wheels = np.abs(cmd[..., 0:1] + np.array([-1, 1]) * cmd[..., 1:2] * b / 2)
    assert wheels.max() <= peer.scenario.robot.params.max_wheel_speed + 1e-9


@pytest.mark.slow
def test_estimates_converge_to_irsim_truth(short_run):
    _, _, _, run = short_run
    est = run.arrays["est_polar"][-20:]
    true = polar_of_pose(run.arrays["pose"][-20:], run.arrays["target"][-20:, None, :])
    assert np.all(np.isfinite(est))
    assert np.abs(est[..., 0] - true[..., 0]).max() < 0.02
    assert np.abs(wrap_angle(est[..., 2] - true[..., 2])).max() < 0.05


def test_same_seed_gives_the_same_numbers_as_the_longer_run(short_run):
    _, _, _, run = short_run
    again = run_irsim(without_events(ec.load_scenario("paper-fig4")), duration=4.0)
    for name in ("pose", "est_polar", "cmd"):
        head = run.arrays[name][:len(again.arrays[name])]
        np.testing.assert_array_equal(again.arrays[name], head, err_msg=name)


def test_scenarios_the_adapter_does_not_model_are_refused_with_every_reason():
    with pytest.raises(ec.ConfigError) as err:
        run_irsim("paper-fig4", duration=1.0)
    lines = str(err.value).splitlines()
    assert len(lines) == 2
    assert "3 events" in lines[0] and "inactive" in lines[1]


@pytest.mark.slow
def test_paper_fig4_without_events_meets_the_two_percent_windows_on_irsim():
    """Seed 0, the scenario's. The distances hold on every seed tried, the angular speed
    not on all (docs/architecture.md, "Peer simulator (IR-SIM)")."""
    run = run_irsim(without_events(ec.load_scenario("paper-fig4")), duration=200.0)
    windows = run.verdict["windows"]
    assert len(windows) == 1 and windows[0]["n"] == 3
    errors = {q: v["max_rel_err"] for q, v in windows[0]["quantities"].items()}
    assert run.verdict["pass"], errors
    assert errors["target_distance"] < 0.01 and errors["consecutive_distance"] < 0.01


@pytest.mark.slow
def test_example_writes_the_run_and_its_figures(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "irsim_fig4.py"
    spec = importlib.util.spec_from_file_location("irsim_fig4", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    code = example.main([str(tmp_path / "out"), "--duration", "3"])
    assert code == 1  # 3 s: shorter than a steady-state window
    assert "FAIL no steady-state window in 3 s" in capsys.readouterr().out
    for name in ("run.npz", "run.json", "trajectories.png", "fig5.png"):
        assert (tmp_path / "out" / name).is_file(), name
    assert example.main([str(tmp_path / "bad"), "--duration", "-1"]) == 2
    assert not (tmp_path / "bad").exists()


def test_irsims_robots_are_driven_by_one_agent_each():
    peer = prepare_irsim(without_events(ec.load_scenario("paper-fig4")), duration=2.0)
    run = run_prepared(peer)
    agents = peer.localization.agents.agents
    assert sorted(agents) == [r.id for r in peer.scenario.robots]
    assert all(type(a) is ec.Agent for a in agents.values())
    assert len({id(a) for a in agents.values()}) == len(agents)
    # each agent localized from its own IR-SIM scans: its belief is the one recorded
    est = run.arrays["est_polar"][-1]
    for col, rid in enumerate(run.ids):
        pose = agents[rid].pose_in_target_frame()
        assert pose is not None and np.allclose(polar_of_pose(pose)[[0, 2]],
                                                est[col, [0, 2]], atol=1e-9)
