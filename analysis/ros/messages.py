"""ROS 2 messages of a run, built with the ``rosbags`` type store (ROS 2 Jazzy's standard
definitions), and the conventions they follow (docs/architecture.md, "ROS 2 bags").

Frames: ``world`` (the simulator's world frame), ``robot_<id>/base_link`` (the robot's
body: x forward, y left, its laser at the origin), ``robot_<id>/odom`` (the robot's
odometric frame: its body at its first odometry message), ``target`` and ``target/odom``
likewise for the target. Stamps are simulated time. Angles become yaw-only quaternions.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["typestore", "stamp_ns", "robot_frame", "robot_topic", "yaw_of_quaternion",
           "laser_scan", "odometry", "twist", "target_estimate", "reference",
           "transforms", "text", "STRING", "SCAN", "ODOM", "TWIST", "ESTIMATE", "REFERENCE", "TF"]

SCAN = "sensor_msgs/msg/LaserScan"
ODOM = "nav_msgs/msg/Odometry"
TWIST = "geometry_msgs/msg/Twist"
ESTIMATE = "geometry_msgs/msg/PoseWithCovarianceStamped"
REFERENCE = "geometry_msgs/msg/PoseStamped"
TF = "tf2_msgs/msg/TFMessage"
STRING = "std_msgs/msg/String"


@cache
def typestore() -> Any:
    """The message types of ROS 2 Jazzy (the same definitions as Humble's for these)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _t(name: str) -> Any:
    return typestore().types[name]


def stamp_ns(t_ns: int) -> Any:
    """A ``builtin_interfaces/msg/Time`` of ``t_ns`` nanoseconds of simulated time."""
    return _t("builtin_interfaces/msg/Time")(sec=int(t_ns // 10**9),
                                             nanosec=int(t_ns % 10**9))


def robot_frame(rid: int | None, which: str = "base_link") -> str:
    """``robot_<id>/base_link`` or ``robot_<id>/odom``; the target's (``rid`` None) is
    ``target`` or ``target/odom``."""
    if rid is None:
        return "target" if which == "base_link" else f"target/{which}"
    return f"robot_{rid}/{which}"


def robot_topic(rid: int | None, name: str) -> str:
    """``/robot_<id>/<name>``, or ``/target/<name>`` for the target (``rid`` None)."""
    return f"/target/{name}" if rid is None else f"/robot_{rid}/{name}"


def text(data: str) -> Any:
    """A ``String``."""
    return _t(STRING)(data=data)


def _header(t_ns: int, frame: str) -> Any:
    return _t("std_msgs/msg/Header")(stamp=stamp_ns(t_ns), frame_id=frame)


def _quaternion(yaw: float) -> Any:
    return _t("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=float(np.sin(yaw / 2)),
                                              w=float(np.cos(yaw / 2)))


def yaw_of_quaternion(q: Any) -> float:
    """The yaw [rad] of a rotation about z (what :func:`_quaternion` wrote)."""
    return float(2.0 * np.arctan2(q.z, q.w))


def _pose(x: float, y: float, yaw: float) -> Any:
    point = _t("geometry_msgs/msg/Point")(x=float(x), y=float(y), z=0.0)
    return _t("geometry_msgs/msg/Pose")(position=point, orientation=_quaternion(yaw))


def _vector(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
    return _t("geometry_msgs/msg/Vector3")(x=float(x), y=float(y), z=float(z))


def laser_scan(t_ns: int, frame: str, ranges: NDArray[np.float64], angle_min: float,
               angle_max: float, period: float, range_min: float, range_max: float) -> Any:
    """A ``LaserScan``: the ranges as float32 (``inf`` no return, ``nan`` an invalid
    reading, as the simulated laser gives them), beams evenly spread from ``angle_min``
    to ``angle_max``, no intensities."""
    n = len(ranges)
    return _t(SCAN)(header=_header(t_ns, frame), angle_min=float(angle_min),
                    angle_max=float(angle_max),
                    angle_increment=float((angle_max - angle_min) / (n - 1)),
                    time_increment=0.0, scan_time=float(period),
                    range_min=float(range_min), range_max=float(range_max),
                    ranges=np.asarray(ranges, dtype=np.float32),
                    intensities=np.zeros(0, dtype=np.float32))


def odometry(t_ns: int, rid: int | None, pose: NDArray[np.float64],
             twist: NDArray[np.float64]) -> Any:
    """An ``Odometry``: ``pose (3,)`` the odometric pose in ``robot_<id>/odom``, and
    ``twist (3,)`` ``(vx, vy, omega)`` the last control step's reading over its period
    (in the body frame; :func:`encircle_core.sim.agent.twist_of_reading`); covariances
    zero (not estimated)."""
    zeros = np.zeros(36)
    pwc = _t("geometry_msgs/msg/PoseWithCovariance")(pose=_pose(*pose), covariance=zeros)
    tw = _t(TWIST)(linear=_vector(twist[0], twist[1]), angular=_vector(z=twist[2]))
    twc = _t("geometry_msgs/msg/TwistWithCovariance")(twist=tw, covariance=zeros.copy())
    return _t(ODOM)(header=_header(t_ns, robot_frame(rid, "odom")),
                    child_frame_id=robot_frame(rid), pose=pwc, twist=twc)


def twist(v: float, omega: float) -> Any:
    """A ``Twist``: forward speed ``v`` [m/s], turn rate ``omega`` [rad/s]."""
    return _t(TWIST)(linear=_vector(v), angular=_vector(z=omega))


def target_estimate(t_ns: int, rid: int, polar: NDArray[np.float64]) -> Any:
    """A ``PoseWithCovarianceStamped``: the target's pose in ``robot_<id>/base_link`` from
    the robot's estimate ``polar = (rho, gamma, phi)``: at ``rho (cos gamma, sin gamma)``,
    its axes (the target frame's) at yaw ``gamma - phi - pi`` (the robot's heading in the
    target frame is ``phi + pi - gamma``); covariance zero (not recorded)."""
    rho, gamma, phi = (float(v) for v in polar)
    yaw = float(np.arctan2(np.sin(gamma - phi - np.pi), np.cos(gamma - phi - np.pi)))
    pwc = _t("geometry_msgs/msg/PoseWithCovariance")(
        pose=_pose(rho * np.cos(gamma), rho * np.sin(gamma), yaw), covariance=np.zeros(36))
    return _t(ESTIMATE)(header=_header(t_ns, robot_frame(rid)), pose=pwc)


def reference(t_ns: int, rho_r: float, phi_r: float) -> Any:
    """A ``PoseStamped`` in ``target``: the reference point ``rho^r (cos phi^r, sin
    phi^r)``, its yaw the reference phase."""
    return _t(REFERENCE)(header=_header(t_ns, "target"),
                         pose=_pose(rho_r * np.cos(phi_r), rho_r * np.sin(phi_r), phi_r))


def transforms(t_ns: int, children: list[tuple[str, NDArray[np.float64]]]) -> Any:
    """A ``TFMessage``: ``world -> child`` for every ``(child, (x, y, yaw))``."""
    out = []
    for child, (x, y, yaw) in children:
        tr = _t("geometry_msgs/msg/Transform")(translation=_vector(x, y),
                                               rotation=_quaternion(yaw))
        out.append(_t("geometry_msgs/msg/TransformStamped")(
            header=_header(t_ns, "world"), child_frame_id=child, transform=tr))
    return _t(TF)(transforms=out)
