"""`encircle export`: a run as a ROS 2 bag, read back with rosbags' reader and compared
with run.npz message by message (1e-9; LaserScan ranges, float32 in ROS, compared at
float32 precision)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

import encircle_core as ec
from analysis.cli import main
from analysis.ros.messages import typestore, yaw_of_quaternion
from analysis.ros.record import replay
from encircle_core.control.geometry import wrap_angle
from encircle_core.sim.agent import TARGET

TOL = 1e-9
DURATION = 10.0


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A 10 s paper-fig4 laser run (no events yet), saved and exported as mcap."""
    root = tmp_path_factory.mktemp("ros-export")
    run = ec.simulate(ec.load_scenario("paper-fig4"), duration=DURATION, seed=0)
    run.save(root / "run")
    assert main(["export", str(root / "run"), "--out", str(root / "bag")]) == 0
    return root, ec.load_run(root / "run")


def _read(bag: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list[tuple[int, object]]] = {}
    store = typestore()
    with Reader(bag) as reader:
        for conn, t_ns, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (t_ns, store.deserialize_cdr(raw, conn.msgtype)))
    return out


def _xy_yaw(pose) -> np.ndarray:
    return np.array([pose.position.x, pose.position.y, yaw_of_quaternion(pose.orientation)])


def _close_angles(a, b) -> bool:
    return bool(np.all(np.abs(wrap_angle(np.asarray(a) - np.asarray(b))) <= TOL))


@pytest.mark.slow
def test_every_run_sample_is_a_message_and_nan_samples_are_skipped(exported):
    root, run = exported
    got = _read(root / "bag")
    a = run.arrays
    stamps = np.round(a["t"] * 1e9).astype(np.int64)
    for c, rid in enumerate(run.ids):
        for topic, key in (("cmd_vel", "cmd"), ("target_estimate", "est_polar"),
                           ("reference", "ref")):
            finite = np.all(np.isfinite(a[key][:, c]), axis=-1)
            msgs = got.get(f"/robot_{rid}/{topic}", [])
            assert [t for t, _ in msgs] == list(stamps[finite]), (rid, topic)
    assert [t for t, _ in got["/tf"]] == list(stamps)
    assert not any(f"/robot_4/{n}" in got for n in ("scan", "odom", "cmd_vel"))  # never joins


@pytest.mark.slow
def test_tf_commands_estimates_and_references_equal_run_npz(exported):
    root, run = exported
    got = _read(root / "bag")
    a = run.arrays
    row = {int(t): s for s, t in enumerate(np.round(a["t"] * 1e9).astype(np.int64))}
    for t_ns, tf in got["/tf"]:
        s = row[t_ns]
        assert abs(t_ns / 1e9 - a["t"][s]) <= TOL
        frames = {tr.child_frame_id: tr for tr in tf.transforms}
        assert all(tr.header.frame_id == "world" for tr in tf.transforms)
        tgt = frames.pop("target").transform.translation
        assert np.allclose([tgt.x, tgt.y], a["target"][s], rtol=0, atol=TOL)
        active = [rid for c, rid in enumerate(run.ids) if a["active"][s, c]]
        assert sorted(frames) == sorted(f"robot_{rid}/base_link" for rid in active)
        for c, rid in enumerate(run.ids):
            if rid in active:
                tr = frames[f"robot_{rid}/base_link"].transform
                assert np.allclose([tr.translation.x, tr.translation.y], a["pose"][s, c, :2],
                                   rtol=0, atol=TOL)
                assert _close_angles(yaw_of_quaternion(tr.rotation), a["pose"][s, c, 2])
    for c, rid in enumerate(run.ids):
        for t_ns, tw in got.get(f"/robot_{rid}/cmd_vel", []):
            assert np.allclose([tw.linear.x, tw.angular.z], a["cmd"][row[t_ns], c], rtol=0,
                               atol=TOL)
            assert tw.linear.y == tw.linear.z == tw.angular.x == tw.angular.y == 0.0
        for t_ns, est in got.get(f"/robot_{rid}/target_estimate", []):
            assert est.header.frame_id == f"robot_{rid}/base_link"
            assert est.header.stamp.sec * 10**9 + est.header.stamp.nanosec == t_ns
            x, y, yaw = _xy_yaw(est.pose.pose)
            rho, gamma, phi = a["est_polar"][row[t_ns], c]
            assert abs(np.hypot(x, y) - rho) <= TOL
            assert _close_angles(np.arctan2(y, x), gamma)
            assert _close_angles(yaw, gamma - phi - np.pi)  # the target's axes, robot frame
        for t_ns, ref in got.get(f"/robot_{rid}/reference", []):
            assert ref.header.frame_id == "target"
            x, y, yaw = _xy_yaw(ref.pose)
            rho_r, phi_r = a["ref"][row[t_ns], c]
            assert abs(np.hypot(x, y) - rho_r) <= TOL
            assert _close_angles(np.arctan2(y, x), phi_r) and _close_angles(yaw, phi_r)


def test_scans_and_odometry_are_what_the_localizers_read(exported):
    root, run = exported
    got = _read(root / "bag")
    record = replay(run, "the run")  # the same re-run the export made, recorded again
    dt = run.scenario.dt
    step_ns = round(dt * 1e9)
    n_scans, kinds = 0, np.zeros(3, dtype=int)
    for k, carriers, ranges in record.scan_log:
        for c, r in zip(carriers, ranges, strict=True):
            topic = "/target/scan" if c == TARGET else f"/robot_{c}/scan"
            frame = "target" if c == TARGET else f"robot_{c}/base_link"
            (scan,) = [m for t, m in got[topic] if t == k * step_ns]
            assert scan.header.frame_id == frame and len(scan.ranges) == 683
            assert scan.ranges.dtype == np.float32
            assert np.array_equal(scan.ranges, r.astype(np.float32), equal_nan=True)
            kinds += [np.isfinite(scan.ranges).sum(), np.isinf(scan.ranges).sum(),
                      np.isnan(scan.ranges).sum()]
            assert abs(scan.angle_max - np.deg2rad(120)) < 1e-6 and scan.range_max == 2.0
            n_scans += 1
    assert np.all(kinds > 0)  # returns, no-returns (inf) and invalid readings (nan) kept
    assert n_scans == sum(len(v) for k, v in got.items() if k.endswith("/scan"))
    assert n_scans == 4 * (int(DURATION / 0.1) + 1)  # 3 robots and the target, 10 Hz
    odom = {(t, topic): m for topic, msgs in got.items() if topic.endswith("/odom")
            for t, m in msgs}
    assert len(odom) == len(record.odom) == 4 * (int(round(DURATION / dt)) + 1)
    for (k, c), (pose, reading) in record.odom.items():
        m = odom[(k * step_ns, "/target/odom" if c == TARGET else f"/robot_{c}/odom")]
        rid = "target" if c == TARGET else f"robot_{c}"
        assert m.header.frame_id == f"{rid}/odom"
        assert m.child_frame_id == ("target" if c == TARGET else f"{rid}/base_link")
        got_pose = _xy_yaw(m.pose.pose)
        assert np.allclose(got_pose[:2], pose[:2], rtol=0, atol=TOL)
        assert _close_angles(got_pose[2], pose[2])
        tw = m.twist.twist
        assert np.allclose([tw.linear.x, tw.linear.y, tw.angular.z], reading / dt, rtol=0,
                           atol=TOL)


@pytest.mark.slow
def test_sqlite3_bag_holds_the_same_messages(exported, tmp_path):
    root, _ = exported
    assert main(["export", str(root / "run"), "--out", str(tmp_path / "db"),
                 "--format", "sqlite3"]) == 0
    assert (tmp_path / "db" / "db.db3").is_file()
    raw = {}
    for bag in (root / "bag", tmp_path / "db"):
        with Reader(bag) as reader:
            raw[bag.name] = sorted((c.topic, t, bytes(d)) for c, t, d in reader.messages())
    assert raw["bag"] == raw["db"]


def test_scenario_as_run_travels_in_the_bag(exported):
    root, run = exported
    (msg,) = _read(root / "bag")["/encircle/scenario"]
    assert json.loads(msg[1].data) == run.scenario.model_dump(mode="json")


def test_export_refuses_a_run_that_does_not_replay(exported, tmp_path, capsys):
    root, run = exported
    arrays = dict(run.arrays)
    arrays["pose"] = arrays["pose"].copy()
    arrays["pose"][5, 0, 0] += 1e-12
    edited = ec.Run(run.scenario, run.seed, run.localization, run.ids, run.forcing, arrays,
                    run.events, run.metrics)
    edited.save(tmp_path / "run")
    capsys.readouterr()
    assert main(["export", str(tmp_path / "run"), "--out", str(tmp_path / "bag")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not reproduce run.npz (pose differ)" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # nothing half-written


def test_export_bad_input_is_one_line_and_writes_nothing(exported, tmp_path, capsys):
    root, _ = exported
    (tmp_path / "file").write_text("not a bag")
    cases = [
        (["export", str(tmp_path / "missing"), "--out", str(tmp_path / "b")], "holds no run"),
        (["export", str(root / "run"), "--out", str(tmp_path / "file")], "is not a ROS 2 bag"),
        (["export", str(root / "run"), "--out", str(tmp_path / "b"), "--format", "bag"],
         "invalid choice"),
    ]
    for argv, words in cases:
        capsys.readouterr()
        if "--format" in argv:  # argparse's own refusal of a choice: exit 2, one line
            with pytest.raises(SystemExit) as stop:
                main(argv)
            assert stop.value.code == 2
        else:
            assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], (argv, err)
    # every problem at once, before any re-run
    assert main(["export", str(tmp_path / "missing"), "--out", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "holds no run" in err[0] and "is not a ROS 2 bag" in err[1]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
    assert (tmp_path / "file").read_text() == "not a bag"


@pytest.fixture(scope="module")
def ideal_run(tmp_path_factory):
    """5 s of paper-fig4 with ideal localization, saved."""
    root = tmp_path_factory.mktemp("ros-ideal")
    ec.simulate(ec.load_scenario("paper-fig4"), duration=5.0, localization="ideal",
                backend="reference").save(root / "run")
    return root / "run"


def test_export_replaces_an_earlier_bag_whole(ideal_run, tmp_path):
    for fmt in ("sqlite3", "mcap"):
        assert main(["export", str(ideal_run), "--out", str(tmp_path / "b"),
                     "--format", fmt]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b"]  # no temporary left
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["b.mcap", "metadata.yaml"]


def test_ideal_run_exports_without_sensor_topics(ideal_run, tmp_path):
    assert main(["export", str(ideal_run), "--out", str(tmp_path / "bag")]) == 0
    topics = set(_read(tmp_path / "bag"))
    assert "/tf" in topics and "/robot_1/target_estimate" in topics
    assert not any(t.endswith(("/scan", "/odom")) for t in topics)
