"""The SIL wire: every message round-trips through its CDR payload, and a payload that is
not one, or that claims another sender than its key's, is refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import encircle_core as ec
from analysis.sil import codec
from encircle_core.localization.chaining import TargetEstimate
from encircle_core.localization.se2 import relative_pose_rows
from encircle_core.sensing.detector import Detections
from encircle_core.sensing.laser import LaserParams, add_noise
from encircle_core.sim.agent import noisy_increments, twist_of_reading
from encircle_core.sim.sensing_config import agent_params

DT_NS = 50_000_000


def _broadcast(sender: int) -> ec.Broadcast:
    rng = np.random.default_rng(1)
    det = Detections(rng.normal(size=(3, 2)), rng.normal(size=(3, 2, 2)))
    return ec.Broadcast(sender, 7, det, 5, ((0.1, -0.2, 0.03), (1e-9, 2.5, -3.0), (0, 0, 0)),
                        (0.5, 0.25, -0.125))


@pytest.mark.parametrize("sender", [2, ec.TARGET])
def test_a_broadcast_round_trips_bit_for_bit(sender) -> None:
    b = _broadcast(sender)
    k, back = codec.decode_broadcast(codec.encode_broadcast(12, DT_NS, b),
                                     codec.key(sender, "radio/broadcast"))
    assert k == 12
    assert (back.sender, back.scan, back.first, back.increments, back.partial) == \
        (b.sender, b.scan, b.first, tuple(map(tuple, np.array(b.increments, float).tolist())),
         b.partial)
    np.testing.assert_array_equal(back.detections.points, b.detections.points)
    np.testing.assert_array_equal(back.detections.covs, b.detections.covs)


def test_a_broadcast_without_scan_or_partial_round_trips() -> None:
    b = ec.Broadcast(3, -1, None, 0, (), None)
    _, back = codec.decode_broadcast(codec.encode_broadcast(0, DT_NS, b), "robot_3/radio/broadcast")
    assert back == b


def test_a_broadcast_carries_its_target_estimate_bit_for_bit() -> None:
    """The estimate teammates localize through (its scan, the target's pose, the hops)."""
    est = TargetEstimate(6, (0.1 + 1e-17, -1.0 / 3.0, 2.5), 2)
    b = dataclasses.replace(_broadcast(2), estimate=est)
    _, back = codec.decode_broadcast(codec.encode_broadcast(12, DT_NS, b),
                                     "robot_2/radio/broadcast")
    assert back.estimate == est
    assert codec.decode_broadcast(codec.encode_broadcast(12, DT_NS, _broadcast(2)),
                                  "robot_2/radio/broadcast")[1].estimate is None


def test_a_broadcast_with_a_target_estimate_that_is_not_finite_is_refused() -> None:
    b = dataclasses.replace(_broadcast(2), estimate=TargetEstimate(6, (np.nan, 0.0, 0.0), 0))
    with pytest.raises(codec.WireError, match="target estimate"):
        codec.decode_broadcast(codec.encode_broadcast(12, DT_NS, b), "robot_2/radio/broadcast")


@pytest.mark.parametrize("phase", [ec.PhaseMessage(4, 1.25, 0.06, 0.0), None])
def test_a_phase_round_trips(phase) -> None:
    data = codec.encode_phase(9, DT_NS, 4, phase)
    k, sender, back = codec.decode_phase(data, "robot_4/radio/phase")
    assert (k, sender, back) == (9, 4, phase)


def test_a_report_round_trips() -> None:
    rep = codec.AgentReport(5, 1, np.array([0.5, 1.0, -2.0]), (0.5, 0.25, 0.06), (0.1, -0.2), 17)
    back = codec.decode_report(codec.encode_report(rep, DT_NS), "robot_1/agent_state")
    np.testing.assert_array_equal(back.polar, rep.polar)
    assert back._replace(polar=None) == rep._replace(polar=None)


def test_the_step_clock_round_trips() -> None:
    clock = codec.StepClock(40, (1, 2, 4), False)
    assert codec.decode_step(codec.encode_step(clock, DT_NS)) == clock


def test_a_scan_round_trips_at_float32() -> None:
    laser = LaserParams()
    r = np.random.default_rng(0).uniform(0.02, 2.0, laser.n_beams)
    r[[3, 4]] = np.inf, np.nan
    k, back = codec.decode_scan(codec.encode_scan(20, DT_NS, 1, r, laser), DT_NS, laser.n_beams)
    assert k == 20
    np.testing.assert_array_equal(back, r.astype(np.float32).astype(float))
    finite = np.isfinite(r)
    # float32: rounded, to half an ulp
    assert 0 < np.abs(back[finite] - r[finite]).max() < 2.0 * 2**-24


def test_a_simulated_scan_crosses_the_wire_bit_for_bit() -> None:
    """The laser model's readings are float32 values: the LaserScan carries them exactly."""
    laser = LaserParams()
    true = np.random.default_rng(0).uniform(0.0, 2.5, (1, laser.n_beams))
    r = add_noise(true, laser, np.random.default_rng(1))[0]
    assert np.isinf(r).any() and np.isnan(r).any()
    k, back = codec.decode_scan(codec.encode_scan(20, DT_NS, 1, r, laser), DT_NS, laser.n_beams)
    np.testing.assert_array_equal(back, r)
    finite = np.isfinite(r)
    assert r[finite].min() >= laser.min_range and r[finite].max() <= laser.max_range


def test_an_odometry_reading_round_trips_to_rounding() -> None:
    u = np.array([0.0123, -0.0004, 0.0031])
    pose = np.array([1.0, 2.0, 0.5])
    twist = twist_of_reading(u, 0.05)
    k, back = codec.decode_odometry(codec.encode_odometry(3, DT_NS, 2, pose, twist), DT_NS, 0.05)
    assert k == 3
    np.testing.assert_allclose(back, u, rtol=1e-15, atol=0)


def test_the_wire_gives_the_odometry_readings_of_the_simulation_loop() -> None:
    """What the world publishes decodes to the bits the loop's agents read (the one
    conversion on both sides), over many draws; the plain reading differs by ulps."""
    sc = ec.load_scenario("paper-fig4")
    before = np.random.default_rng(2).uniform(-1, 1, (4000, 3))
    after = before + np.random.default_rng(3).normal(0, 0.01, before.shape)
    twists = ec.SensorWorld(sc).twists(before, after)
    readings = ec.SensorWorld(sc).odometry(before, after)
    plain = noisy_increments(relative_pose_rows(before, after), agent_params(sc.localization),
                             np.random.default_rng(sc.seed))
    pose = np.zeros(3)
    back = np.array([codec.decode_odometry(codec.encode_odometry(1, DT_NS, 0, pose, t), DT_NS,
                                           sc.dt)[1] for t in twists])
    np.testing.assert_array_equal(back, readings)
    np.testing.assert_allclose(plain, readings, rtol=1e-15, atol=0)
    assert (plain != readings).any()


def test_a_payload_claiming_another_sender_is_refused() -> None:
    data = codec.encode_broadcast(1, DT_NS, _broadcast(2))
    with pytest.raises(codec.WireError, match="claims sender 2, the key is robot_3's"):
        codec.decode_broadcast(data, "robot_3/radio/broadcast")
    with pytest.raises(codec.WireError, match="claims sender 2"):
        codec.decode_phase(codec.encode_phase(1, DT_NS, 2, None), "target/radio/phase")


@pytest.mark.parametrize("decode", [
    lambda d: codec.decode_broadcast(d, "robot_1/radio/broadcast"),
    lambda d: codec.decode_phase(d, "robot_1/radio/phase"),
    lambda d: codec.decode_report(d, "robot_1/agent_state"),
    lambda d: codec.decode_scan(d, DT_NS, 683),
    lambda d: codec.decode_odometry(d, DT_NS, 0.05),
    codec.decode_step,
], ids=["broadcast", "phase", "report", "scan", "odom", "step"])
def test_a_malformed_payload_is_a_wire_error(decode) -> None:
    for junk in (b"", b"\x00\x01\x00\x00garbage", bytes(range(256))):
        with pytest.raises(codec.WireError):
            decode(junk)


def _tampered_broadcast(field: str, keep: slice) -> bytes:
    """A well-formed broadcast on the wire with one of its arrays cut to ``keep``."""
    store = codec.typestore()
    msg = store.deserialize_cdr(codec.encode_broadcast(1, DT_NS, _broadcast(1)),
                                codec.MESSAGE_TYPES["Broadcast"])
    setattr(msg, field, getattr(msg, field)[keep])
    return bytes(store.serialize_cdr(msg, codec.MESSAGE_TYPES["Broadcast"]))


def test_a_broadcast_with_inconsistent_arrays_is_refused() -> None:
    with pytest.raises(codec.WireError, match="covariance"):
        codec.decode_broadcast(_tampered_broadcast("covariances", slice(None, -1)),
                               "robot_1/radio/broadcast")


def test_the_message_definitions_are_kept_as_msg_files() -> None:
    for name in codec.MESSAGE_TYPES:
        text = (codec.MSG_DIR / f"{name}.msg").read_text()
        assert "std_msgs/Header header" in text or "builtin_interfaces/Time" in text


def test_a_broadcast_whose_increments_do_not_span_its_scans_is_refused() -> None:
    with pytest.raises(codec.WireError, match="carries 2 of them"):
        codec.decode_broadcast(_tampered_broadcast("increments", slice(None, -3)),
                               "robot_1/radio/broadcast")


def test_a_missed_scan_restarts_what_a_carrier_sends() -> None:
    """A real-time step whose scan came too late is skipped; the increments sent after it
    start at the next scan, so a teammate never reads past the end of them."""
    carrier = ec.Carrier.from_scenario(ec.load_scenario("paper-fig4"), 1)
    none = Detections(np.zeros((0, 2)), np.zeros((0, 2, 2)))
    for m in (0, 1, 2, 4, 5):
        carrier.read_odometry((0.01, 0.0, 0.001))
        carrier.read_detections(m, none)
        b = carrier.broadcast()
        assert len(b.increments) == b.scan - b.first + 1
        codec.decode_broadcast(codec.encode_broadcast(m, DT_NS, b), "robot_1/radio/broadcast")
    assert (b.first, b.scan) == (4, 5)
    assert b.increment(3, 0) is None


def test_robots_with_their_own_gains_are_refused_by_the_sil_in_one_line() -> None:
    """The wire's phase messages carry no gains, so a robot could not take its
    neighbours' own phase gains: the SIL says so rather than run other numbers."""
    from analysis.sil.supervisor import supported

    sc = ec.load_scenario("paper-fig4")
    assert supported(sc) == []
    own = sc.replace(robots=[{"id": r.id, "pose": list(r.pose), "active": r.active,
                              "planner": {"K_phi": 0.3} if r.id == 1 else None}
                             for r in sc.robots])
    lines = supported(own)
    assert len(lines) == 1 and "own planner gains" in lines[0] and "\n" not in lines[0]
