"""The software-in-the-loop wire: key expressions and CDR payloads (docs/architecture.md,
"Software in the loop").

Sensor and command topics are standard ROS 2 messages built by
:mod:`analysis.ros.messages` (``LaserScan``, ``Odometry``, ``Twist``); the radio's messages,
the robots' telemetry and the lockstep clock are the ``encircle_msgs`` definitions kept
as ``.msg`` files beside this module (a ROS 2 user builds them as a package), registered
in a ``rosbags`` type store. Keys are the ROS topic names without the leading slash, as
zenoh-bridge-ros2dds maps them. A decoder raises :class:`WireError` for a payload it cannot
read or whose sender is not the key's id; the receiver logs and ignores it.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from analysis.ros import messages as ros
from encircle_core.localization.chaining import TargetEstimate
from encircle_core.sensing.detector import Detections
from encircle_core.sim.agent import TARGET, reading_of_twist
from encircle_core.sim.agent_control import PhaseMessage
from encircle_core.sim.robot_agent import Broadcast

__all__ = ["WireError", "MESSAGE_TYPES", "typestore", "carrier_name", "key", "id_of_key",
           "StepClock", "encode_step", "decode_step", "encode_scan", "decode_scan",
           "encode_odometry", "decode_odometry", "encode_broadcast", "decode_broadcast",
           "encode_phase", "decode_phase", "AgentReport", "encode_report", "decode_report",
           "encode_twist", "STEP_KEY", "HELLO_KEY"]

MSG_DIR = Path(__file__).with_name("msg")
#: The custom message types, by ROS 2 name: their definitions are ``msg/<Name>.msg``.
MESSAGE_TYPES = {name: f"encircle_msgs/msg/{name}"
                 for name in ("Broadcast", "Phase", "AgentState", "Step")}
STEP_KEY = "encircle/step"
HELLO_KEY = "encircle/hello"


class WireError(ValueError):
    """A payload that cannot be read, or that claims another sender than its key's."""


@cache
def typestore() -> Any:
    """ROS 2 Jazzy's standard types plus the ``encircle_msgs`` definitions."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    for name, full in MESSAGE_TYPES.items():
        store.register(get_types_from_msg((MSG_DIR / f"{name}.msg").read_text(), full))
    return store


def carrier_name(cid: int) -> str:
    """``robot_<id>``, or ``target`` for :data:`~encircle_core.sim.agent.TARGET`."""
    return "target" if cid == TARGET else f"robot_{cid}"


def key(cid: int, topic: str) -> str:
    """The key expression of a carrier's topic: ``robot_<id>/<topic>``, ``target/<topic>``."""
    return f"{carrier_name(cid)}/{topic}"


def id_of_key(key_expr: str) -> int:
    """The carrier id a key names (``robot_3/scan`` -> 3, ``target/...`` -> TARGET)."""
    head = key_expr.split("/", 1)[0]
    if head == "target":
        return TARGET
    if head.startswith("robot_") and head[6:].isdigit():
        return int(head[6:])
    raise WireError(f"key {key_expr!r} names no carrier")


def _serialize(msg: Any, typename: str) -> bytes:
    return bytes(typestore().serialize_cdr(msg, typename))


def _deserialize(data: bytes, typename: str) -> Any:
    try:
        return typestore().deserialize_cdr(data, typename)
    except Exception as exc:  # rosbags raises assorted errors on truncated or bad CDR
        raise WireError(f"not a {typename}: {type(exc).__name__}: {exc}") from None


def _t(name: str) -> Any:
    return typestore().types[name]


def _step_of_stamp(stamp: Any, dt_ns: int) -> int:
    return int(round((stamp.sec * 10**9 + stamp.nanosec) / dt_ns))


def _header(k: int, dt_ns: int, frame: str) -> Any:
    return _t("std_msgs/msg/Header")(stamp=ros.stamp_ns(k * dt_ns), frame_id=frame)


def _check_sender(claimed: int, key_expr: str) -> None:
    owner = id_of_key(key_expr)
    if claimed != owner:
        raise WireError(f"{key_expr}: the payload claims sender {claimed}, the key is "
                        f"{carrier_name(owner)}'s")


class StepClock(NamedTuple):
    """One lockstep tick: step ``k``, the robots taking part, whether the run is over."""

    step: int
    active: tuple[int, ...]
    stop: bool


def encode_step(clock: StepClock, dt_ns: int) -> bytes:
    """``encircle_msgs/msg/Step``."""
    msg = _t(MESSAGE_TYPES["Step"])(stamp=ros.stamp_ns(clock.step * dt_ns), step=clock.step,
                                    active=np.array(clock.active, dtype=np.int32),
                                    stop=clock.stop)
    return _serialize(msg, MESSAGE_TYPES["Step"])


def decode_step(data: bytes) -> StepClock:
    msg = _deserialize(data, MESSAGE_TYPES["Step"])
    return StepClock(int(msg.step), tuple(int(i) for i in msg.active), bool(msg.stop))


def encode_scan(k: int, dt_ns: int, cid: int, ranges: NDArray[np.float64], laser: Any) -> bytes:
    """``sensor_msgs/msg/LaserScan`` of carrier ``cid`` at step ``k`` (ranges as float32,
    the message's type)."""
    msg = ros.laser_scan(k * dt_ns, ros.robot_frame(None if cid == TARGET else cid), ranges,
                         -laser.fov / 2, laser.fov / 2, laser.period, laser.min_range,
                         laser.max_range)
    return _serialize(msg, ros.SCAN)


def decode_scan(data: bytes, dt_ns: int, beams: int) -> tuple[int, NDArray[np.float64]]:
    """The step and the ranges ``(beams,)`` of a scan."""
    msg = _deserialize(data, ros.SCAN)
    if len(msg.ranges) != beams:
        raise WireError(f"a scan of {len(msg.ranges)} beams, the laser has {beams}")
    return _step_of_stamp(msg.header.stamp, dt_ns), np.asarray(msg.ranges, dtype=float)


def encode_odometry(k: int, dt_ns: int, cid: int, pose: NDArray[np.float64],
                    twist: NDArray[np.float64]) -> bytes:
    """``nav_msgs/msg/Odometry`` at step ``k``: the odometric pose and the twist of the
    last period (:meth:`encircle_core.sim.sensor_world.SensorWorld.twists`)."""
    msg = ros.odometry(k * dt_ns, None if cid == TARGET else cid, pose, twist)
    return _serialize(msg, ros.ODOM)


def decode_odometry(data: bytes, dt_ns: int, dt: float) -> tuple[int, tuple[float, ...]]:
    """The step and the reading ``(dx, dy, dtheta)`` over the last period (the twist
    times ``dt``, :func:`~encircle_core.sim.agent.reading_of_twist`: the bits the
    simulation loop's agents get)."""
    msg = _deserialize(data, ros.ODOM)
    tw = msg.twist.twist
    reading = tuple(reading_of_twist([tw.linear.x, tw.linear.y, tw.angular.z], dt).tolist())
    if not all(np.isfinite(reading)):
        raise WireError("an odometry reading that is not finite")
    return _step_of_stamp(msg.header.stamp, dt_ns), reading


def encode_twist(v: float, omega: float) -> bytes:
    """``geometry_msgs/msg/Twist`` (``robot_<id>/cmd_vel``)."""
    return _serialize(ros.twist(v, omega), ros.TWIST)


def encode_broadcast(k: int, dt_ns: int, b: Broadcast) -> bytes:
    """``encircle_msgs/msg/Broadcast`` of step ``k``."""
    det, est = b.detections, b.estimate
    points = np.zeros(0) if det is None else np.asarray(det.points, dtype=float).ravel()
    covs = np.zeros(0) if det is None else np.asarray(det.covs, dtype=float).ravel()
    msg = _t(MESSAGE_TYPES["Broadcast"])(
        header=_header(k, dt_ns, ros.robot_frame(None if b.sender == TARGET else b.sender)),
        step=k, sender=b.sender, scan=b.scan, has_detections=det is not None,
        points=points, covariances=covs, first=b.first,
        increments=np.array(b.increments, dtype=float).reshape(-1),
        has_partial=b.partial is not None,
        partial=np.array(b.partial if b.partial is not None else (0.0, 0.0, 0.0)),
        has_estimate=est is not None, estimate_scan=-1 if est is None else est.scan,
        estimate=np.array((0.0, 0.0, 0.0) if est is None else est.pose, dtype=float),
        estimate_hops=0 if est is None else est.hops)
    return _serialize(msg, MESSAGE_TYPES["Broadcast"])


def decode_broadcast(data: bytes, key_expr: str) -> tuple[int, Broadcast]:
    """The step and the :class:`~encircle_core.sim.robot_agent.Broadcast`."""
    msg = _deserialize(data, MESSAGE_TYPES["Broadcast"])
    _check_sender(int(msg.sender), key_expr)
    points, covs, incs = (np.asarray(a, dtype=float) for a in
                          (msg.points, msg.covariances, msg.increments))
    k = len(points) // 2
    if len(points) % 2 or len(covs) != 4 * k or len(incs) % 3:
        raise WireError(f"{key_expr}: a broadcast with {len(points)} point and {len(covs)} "
                        f"covariance numbers and {len(incs)} increment numbers")
    if not (np.isfinite(points).all() and np.isfinite(covs).all() and np.isfinite(incs).all()):
        raise WireError(f"{key_expr}: a broadcast with numbers that are not finite")
    if len(incs) // 3 != int(msg.scan) - int(msg.first) + 1:
        raise WireError(f"{key_expr}: a broadcast of scan {msg.scan} with increments from "
                        f"scan {msg.first} carries {len(incs) // 3} of them")
    det = Detections(points.reshape(k, 2), covs.reshape(k, 2, 2)) if msg.has_detections \
        else None
    increments = tuple(tuple(row) for row in incs.reshape(-1, 3).tolist())
    partial = tuple(np.asarray(msg.partial, dtype=float).tolist()) if msg.has_partial else None
    estimate = None
    if msg.has_estimate:
        pose = np.asarray(msg.estimate, dtype=float)
        if not np.isfinite(pose).all() or int(msg.estimate_hops) < 0:
            raise WireError(f"{key_expr}: a target estimate with numbers that are not "
                            f"finite or {msg.estimate_hops} hops")
        estimate = TargetEstimate(int(msg.estimate_scan), tuple(pose.tolist()),  # type: ignore[arg-type]
                                  int(msg.estimate_hops))
    return int(msg.step), Broadcast(int(msg.sender), int(msg.scan), det, int(msg.first),
                                    increments, partial, estimate)  # type: ignore[arg-type]


def encode_phase(k: int, dt_ns: int, sender: int, phase: PhaseMessage | None) -> bytes:
    """``encircle_msgs/msg/Phase`` of step ``k`` (``valid`` false: no phase yet)."""
    p = phase or PhaseMessage(sender, 0.0, 0.0, 0.0)
    msg = _t(MESSAGE_TYPES["Phase"])(header=_header(k, dt_ns, "target"), step=k, sender=sender,
                                     valid=phase is not None, phase=p.phase,
                                     omega_r=p.Omega_r, forcing=p.forcing)
    return _serialize(msg, MESSAGE_TYPES["Phase"])


def decode_phase(data: bytes, key_expr: str) -> tuple[int, int, PhaseMessage | None]:
    """The step, the sender and its :class:`PhaseMessage` (None: no phase yet)."""
    msg = _deserialize(data, MESSAGE_TYPES["Phase"])
    _check_sender(int(msg.sender), key_expr)
    if not msg.valid:
        return int(msg.step), int(msg.sender), None
    if not np.isfinite([msg.phase, msg.omega_r, msg.forcing]).all():
        raise WireError(f"{key_expr}: a phase that is not finite")
    return int(msg.step), int(msg.sender), PhaseMessage(int(msg.sender), float(msg.phase),
                                                        float(msg.omega_r), float(msg.forcing))


class AgentReport(NamedTuple):
    """A robot's telemetry of one step (``encircle_msgs/msg/AgentState``)."""

    step: int
    robot: int
    polar: NDArray[np.float64] | None
    reference: tuple[float, float, float]
    """``(rho^r, phi^r, Omega^r)`` before the step."""
    command: tuple[float, float]
    hypotheses: int


def encode_report(r: AgentReport, dt_ns: int) -> bytes:
    msg = _t(MESSAGE_TYPES["AgentState"])(
        header=_header(r.step, dt_ns, ros.robot_frame(r.robot)), step=r.step, robot=r.robot,
        has_belief=r.polar is not None,
        polar=np.zeros(3) if r.polar is None else np.asarray(r.polar, dtype=float),
        rho_r=r.reference[0], phi_r=r.reference[1], omega_r=r.reference[2],
        v=r.command[0], omega=r.command[1], hypotheses=r.hypotheses)
    return _serialize(msg, MESSAGE_TYPES["AgentState"])


def decode_report(data: bytes, key_expr: str) -> AgentReport:
    msg = _deserialize(data, MESSAGE_TYPES["AgentState"])
    _check_sender(int(msg.robot), key_expr)
    if not np.isfinite([msg.v, msg.omega]).all():
        raise WireError(f"{key_expr}: a command that is not finite")
    polar = np.asarray(msg.polar, dtype=float).copy() if msg.has_belief else None
    return AgentReport(int(msg.step), int(msg.robot), polar,
                       (float(msg.rho_r), float(msg.phi_r), float(msg.omega_r)),
                       (float(msg.v), float(msg.omega)), int(msg.hypotheses))
