"""`encircle localize`: the detector and mutual localizer run offline on an exported
laser run's scans and odometry reproduce that run's estimates.

The bag's ranges are the run's (the laser's readings are float32 values, a LaserScan's
type); the odometry is taken back from float64 poses and quaternions, so not bit for
bit: the estimates agree to 1e-12 (m and rad; measured below 1.2e-14), with the same
steps with and without an estimate and the same hypothesis counts (the same discrete
decisions). Without the scenario the beam angles come from the scans' float32 angles
(1e-6)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

import encircle_core as ec
from analysis.cli import main
from analysis.ros import messages as msg
from analysis.ros.bagfile import write_bag
from encircle_core.control.geometry import wrap_angle
from encircle_core.sim.scenario import scenario_from_dict

TOL = 1e-12
SCAN_ANGLES_TOL = 1e-6


@pytest.fixture(scope="module")
def laser_bag(tmp_path_factory):
    """12 s of paper-fig4 with the laser, robot 4 joining at 4 s and robot 2 kidnapped at
    8 s, and its bag."""
    root = tmp_path_factory.mktemp("ros-localize")
    data = ec.load_scenario("paper-fig4").model_dump(mode="json")
    data["events"] = [{"time": 4.0, "kind": "join", "robot": 4},
                      {"time": 8.0, "kind": "kidnap", "robot": 2}]
    scenario = scenario_from_dict(data | {"duration": 12.0})
    ec.simulate(scenario, seed=1).save(root / "run")
    assert main(["export", str(root / "run"), "--out", str(root / "bag")]) == 0
    return root, ec.load_run(root / "run")


def _at_run_steps(root, run, name, robots=(1, 2, 3, 4)):
    with np.load(root / name / "estimates.npz") as z:
        t, ids, est, hyp = z["t"], list(z["ids"]), z["est_polar"], z["hypotheses"]
    assert ids == list(robots)
    rows = np.searchsorted(np.round(t * 1e9), np.round(run.arrays["t"] * 1e9))
    assert np.allclose(t[rows], run.arrays["t"], rtol=0, atol=1e-9)
    cols = [run.ids.index(i) for i in ids]
    return est[rows], hyp[rows], run.arrays["est_polar"][:, cols], \
        run.arrays["hypotheses"][:, cols]


def _max_error(a, b):
    err = np.abs(a - b)
    err[..., 1:] = np.abs(wrap_angle(a[..., 1:] - b[..., 1:]))
    return float(np.nanmax(err))


@pytest.mark.slow
def test_localize_reproduces_the_runs_estimates(laser_bag, capsys):
    root, run = laser_bag
    bare = root / "bag" / "bag.mcap"  # the storage file alone also carries the scenario
    assert main(["localize", str(bare), "--out", str(root / "est")]) == 0
    assert "robot 2:" in capsys.readouterr().out
    est, hyp, want, want_hyp = _at_run_steps(root, run, "est")
    assert np.array_equal(np.isnan(est), np.isnan(want))
    have = np.isfinite(want[..., 0])
    assert have[:, 3].any() and not have[:40, 3].any()  # robot 4 from its join at 4 s
    assert have[:80, 1].any() and not have[80:, 1].any()  # robot 2 until 8 s
    assert _max_error(est, want) <= TOL
    assert np.array_equal(hyp, want_hyp, equal_nan=True)
    info = json.loads((root / "est" / "estimates.json").read_text())
    assert info["parameters"] == "the bag's scenario" and "ideal" in info["radio"]
    assert info["target"].startswith("cooperating")


@pytest.mark.slow
def test_a_silent_target_is_identified_offline_as_in_the_run(tmp_path):
    """No /target topics: each robot identifies the target; its phases come out in its
    odometric axes, which the run turned to the world's by its start heading."""
    scenario = ec.load_scenario("noncooperating")
    run = ec.simulate(scenario, duration=10.0, seed=2)
    run.save(tmp_path / "run")
    assert main(["export", str(tmp_path / "run"), "--out", str(tmp_path / "bag")]) == 0
    assert main(["localize", str(tmp_path / "bag"), "--out", str(tmp_path / "est")]) == 0
    est, hyp, want, want_hyp = _at_run_steps(tmp_path, run, "est", [1, 2, 3])
    heading = np.array([r.pose[2] for r in scenario.robots[:3]])
    est[..., 2] = wrap_angle(est[..., 2] + heading)
    assert np.array_equal(np.isnan(est), np.isnan(want))
    assert np.isfinite(want).sum() > 200  # identified within the 10 s
    assert _max_error(est, want) <= TOL
    assert np.array_equal(hyp, want_hyp, equal_nan=True)
    info = json.loads((tmp_path / "est" / "estimates.json").read_text())
    assert info["target"].startswith("silent")


def _copy(bag, out, keep):
    """Copy the messages of ``bag`` for which ``keep(topic, stamp)`` into ``out``."""
    store = msg.typestore()
    with Reader(bag) as reader:
        items = [(c.topic, c.msgtype, t, store.deserialize_cdr(d, c.msgtype))
                 for c, t, d in reader.messages() if keep(c.topic, t)]
    write_bag(out, "mcap", items)


@pytest.mark.slow
def test_a_bag_without_a_scenario_localizes_with_the_scans_geometry(laser_bag):
    root, run = laser_bag
    _copy(root / "bag", root / "users", lambda topic, _: topic != "/encircle/scenario")
    assert main(["localize", str(root / "users"), "--out", str(root / "est-users")]) == 0
    est, hyp, want, want_hyp = _at_run_steps(root, run, "est-users")
    # the beam angles now come from the float32 angle_min / angle_max: a few 1e-8 rad
    assert np.array_equal(np.isnan(est), np.isnan(want))
    assert _max_error(est, want) <= SCAN_ANGLES_TOL
    info = json.loads((root / "est-users" / "estimates.json").read_text())
    assert info["parameters"] == "defaults, laser from scans"


@pytest.mark.slow
def test_bad_bags_are_one_line_each_and_nothing_is_written(laser_bag, tmp_path, capsys):
    root, _ = laser_bag
    no_scans = tmp_path / "no-scans"
    _copy(root / "bag", no_scans, lambda topic, _: not topic.endswith("/scan"))
    odd = tmp_path / "odd"
    _copy(root / "bag", odd, lambda topic, _: topic in ("/robot_1/scan", "/robot_1/odom",
                                                     "/target/scan", "/target/odom"))
    with Reader(root / "bag") as reader:  # a LaserScan on a topic of another layout
        conn = next(c for c in reader.connections if c.topic == "/robot_2/scan")
        t, raw = next((t, d) for c, t, d in reader.messages(connections=[conn]))
    scan = msg.typestore().deserialize_cdr(raw, conn.msgtype)
    store = msg.typestore()
    with Reader(odd) as reader:
        items = [(c.topic, c.msgtype, tt, store.deserialize_cdr(d, c.msgtype))
                 for c, tt, d in reader.messages()]
    write_bag(odd, "mcap", [("/laser/scan", msg.SCAN, t, scan)] + items)
    no_odom = tmp_path / "no-odom"
    _copy(root / "bag", no_odom, lambda topic, _: topic != "/target/odom")
    skipping = tmp_path / "skipping"  # robot 3 drops the scans of 1 s to 2 s
    _copy(root / "bag", skipping, lambda topic, t: topic != "/robot_3/scan"
          or not 1e9 <= t < 2e9)
    cases = [
        (no_scans, ["has no scans"]),
        (odd, ["unknown topic layout: sensor_msgs/msg/LaserScan on '/laser/scan'"]),
        (no_odom, ["has scans and no odometry of the target"]),
        (skipping, ["robot 3 skips 10 scans that the others took (first at 1.000 s)"]),
        (tmp_path / "missing", ["does not exist"]),
        (root / "run" / "run.json", ["is not a readable ROS 2 bag"]),
    ]
    for bag, words in cases:
        capsys.readouterr()
        assert main(["localize", str(bag), "--out", str(tmp_path / "out")]) == 2, bag
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == len(words), err
        for line, w in zip(err, words, strict=True):
            assert line.startswith("encircle localize: error: ") and w in line, err
    assert not (tmp_path / "out").exists()
