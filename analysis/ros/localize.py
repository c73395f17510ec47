"""``encircle localize``: the project's detector and mutual localizer run offline on the
scans and odometry of a ROS 2 bag (:class:`encircle_core.sim.onboard.Agents`, the code
the laser loop runs), with the ideal radio: every carrier holds every other's news in the
step it is sent.

The bag's layout: ``/robot_<id>/scan`` (``LaserScan``) and ``/robot_<id>/odom``
(``Odometry``, the robot's pose in its odometric frame) per robot, and ``/target/scan``
and ``/target/odom`` for a cooperating target. Without them the target is silent: each
robot identifies it (:mod:`encircle_core.localization.target`) and its estimate is in its
own odometric axes (its body at its first odometry message), centred on the target;
``run.npz`` turns those to the world's axes, which a bag of real robots does not know.
The control steps are the stamps of the odometry; a robot takes part from its first
odometry message and leaves at a step without one. As in the loop, the carriers scan
together, at stamps where each has its odometry (a bag that breaks this is refused).
The localizer's parameters are the scenario's when the bag carries one (``encircle
export`` writes it), else the defaults with the laser's geometry read from the scans.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from analysis.ros import messages as msg
from analysis.ros.bagfile import load_reporting, open_bag
from encircle_core.control.geometry import polar_of_pose
from encircle_core.errors import ConfigError
from encircle_core.io import write_atomic, write_json_atomic
from encircle_core.localization.se2 import relative_pose
from encircle_core.sim.agent import TARGET, AgentParams

__all__ = ["Recording", "Estimates", "read_recording", "localize", "localize_bag"]

_TOPIC = re.compile(r"^/(?:robot_(\d+)|(target))/(scan|odom)$")


class Recording(NamedTuple):
    """The scans and odometry of a bag, per carrier (``TARGET`` for the target)."""

    odom: dict[int, dict[int, NDArray[np.float64]]]
    """carrier -> stamp [ns] -> odometric pose ``(x, y, yaw)``."""
    scans: dict[int, dict[int, NDArray[np.float64]]]
    """carrier -> stamp [ns] -> ranges (float64 of the bag's float32)."""
    geometry: tuple[int, float, float, float, float, float]
    """The scans' ``(beams, angle_min, angle_max, scan_time, range_min, range_max)``."""
    scenario: dict[str, Any] | None
    """The scenario the bag carries (``encircle export``), or None."""


class Estimates(NamedTuple):
    """Every robot's estimate of its polar state about the target at every control step
    (phases in the target's axes, or in the robot's odometric axes for a silent target)."""

    t: NDArray[np.float64]
    """``(T,)`` stamps [s]."""
    ids: list[int]
    est_polar: NDArray[np.float64]
    """``(T, N, 3)`` ``(rho, gamma, phi)``, NaN where the robot has none or is absent."""
    hypotheses: NDArray[np.float64]
    """``(T, N)`` hypotheses its filters hold (NaN while absent)."""
    cooperating: bool
    """Whether the target scanned and talked (else the phases are odometric)."""


def read_recording(bag: str | os.PathLike) -> Recording:
    """Read the scans and odometry of ``bag``.

    Raises
    ------
    ConfigError
        One line per problem: an unreadable bag, no scans, scans or odometry on topics
        of another layout, a carrier with scans and no odometry (or the reverse), scans
        of different geometries, carriers out of step (:func:`_out_of_step`).

    Messages are taken at their header stamps (the sensor's time), not at the time the
    bag recorded them.
    """
    from analysis.ros.export import SCENARIO_TOPIC

    reader = open_bag(bag)
    try:
        problems: list[str] = []
        wanted = []
        scenario = None
        for conn in reader.connections:
            if conn.topic == SCENARIO_TOPIC and conn.msgtype == msg.STRING:
                scenario = _scenario(reader, conn)
            if conn.msgtype not in (msg.SCAN, msg.ODOM):
                continue
            m = _TOPIC.match(conn.topic)
            kind = "scan" if conn.msgtype == msg.SCAN else "odom"
            if m is None or m.group(3) != kind:
                problems.append(f"unknown topic layout: {conn.msgtype} on {conn.topic!r} "
                                f"(expected /robot_<id>/{kind} or /target/{kind})")
                continue
            wanted.append(conn)
        odom: dict[int, dict[int, NDArray[np.float64]]] = {}
        scans: dict[int, dict[int, NDArray[np.float64]]] = {}
        geometries: set[tuple[int, float, float, float, float, float]] = set()
        store = msg.typestore()
        for conn, _, raw in reader.messages(connections=wanted) if wanted else ():
            m = _TOPIC.match(conn.topic)
            c = TARGET if m.group(2) else int(m.group(1))
            data = store.deserialize_cdr(raw, conn.msgtype)
            t_ns = data.header.stamp.sec * 10**9 + data.header.stamp.nanosec
            if conn.msgtype == msg.SCAN:
                r = np.asarray(data.ranges, dtype=np.float32).astype(np.float64)
                scans.setdefault(c, {})[t_ns] = r
                geometries.add((len(r), data.angle_min, data.angle_max, data.scan_time,
                                data.range_min, data.range_max))
            else:
                p = data.pose.pose
                odom.setdefault(c, {})[t_ns] = np.array(
                    [p.position.x, p.position.y, msg.yaw_of_quaternion(p.orientation)])
    finally:
        reader.close()
    name = f"{str(bag)!r}"
    if not scans:
        problems.append(f"{name} has no scans (sensor_msgs/msg/LaserScan on "
                        "/robot_<id>/scan): nothing to localize from")
    for c in sorted(set(scans) | set(odom)) if scans else ():
        who = "the target" if c == TARGET else f"robot {c}"
        if c not in odom:
            problems.append(f"{name} has scans and no odometry of {who}")
        elif c not in scans:
            problems.append(f"{name} has odometry and no scans of {who}")
    if len(geometries) > 1:
        problems.append(f"{name}'s scans differ in geometry (beams, angles, ranges): "
                        f"{len(geometries)} kinds")
    if not problems:
        problems = _out_of_step(odom, scans)
    if problems:
        raise ConfigError("\n".join(problems))
    return Recording(odom, scans, geometries.pop(), scenario)


def _out_of_step(odom: dict[int, dict[int, NDArray[np.float64]]],
                 scans: dict[int, dict[int, NDArray[np.float64]]]) -> list[str]:
    """What breaks the loop's model of time (module notes): a scan without the carrier's
    odometry at its stamp, or a carrier present (odometry) that skips a scan the others
    took (the carriers scan together)."""
    out = []
    scan_stamps = {t for per in scans.values() for t in per}
    for c in sorted(odom):
        who = "the target" if c == TARGET else f"robot {c}"
        lone = [t for t in scans[c] if t not in odom[c]]
        if lone:
            out.append(f"{who} has {len(lone)} scans at stamps without its odometry "
                       f"(first at {lone[0] / 1e9:.3f} s): localize needs both there")
        skipped = [t for t in odom[c] if t in scan_stamps and t not in scans[c]]
        if skipped:
            out.append(f"{who} skips {len(skipped)} scans that the others took (first at "
                       f"{skipped[0] / 1e9:.3f} s): the carriers must scan together")
    return out


def _scenario(reader: Any, conn: Any) -> dict[str, Any] | None:
    """The scenario on ``conn`` (its first message; None without one).

    Raises
    ------
    ConfigError
        When that message is not a scenario's JSON object.
    """
    for _, _, raw in reader.messages(connections=[conn]):
        try:
            data = json.loads(msg.typestore().deserialize_cdr(raw, conn.msgtype).data)
        except ValueError:
            data = None
        if not isinstance(data, dict):
            raise ConfigError(f"{conn.topic} holds no scenario (a JSON object)")
        return data
    return None


def _params(rec: Recording) -> AgentParams:
    """The localizer's parameters (module notes), checked against the scans' geometry."""
    from dataclasses import replace

    from encircle_core.sensing.laser import LaserParams
    from encircle_core.sim.scenario import scenario_from_dict
    from encircle_core.sim.sensing_config import agent_params

    beams, lo, hi, period, rmin, rmax = rec.geometry
    if rec.scenario is None:
        base = AgentParams()
        laser = LaserParams(n_beams=beams, fov=float(hi - lo),
                            rate_hz=1.0 / period if period > 0 else base.laser.rate_hz,
                            min_range=float(rmin), max_range=float(rmax),
                            range_sigma=base.laser.range_sigma,
                            dropout_prob=base.laser.dropout_prob)
        return replace(base, laser=laser)
    params = agent_params(scenario_from_dict(rec.scenario, origin="the bag").localization)
    laser = params.laser
    f32 = float(np.finfo(np.float32).eps) * 4
    if beams != laser.n_beams or abs(lo + laser.fov / 2) > f32 or \
            abs(hi - laser.fov / 2) > f32 or abs(rmax - laser.max_range) > f32 * rmax:
        raise ConfigError(f"the bag's scans ({beams} beams over [{lo:.6f}, {hi:.6f}] rad, "
                          f"range {rmax} m) are not its scenario's laser ({laser.n_beams} "
                          f"beams over {laser.fov:.6f} rad, range {laser.max_range} m)")
    return params


def localize(rec: Recording) -> Estimates:
    """Run the localizer over ``rec`` (module notes); the estimates at every stamp."""
    from encircle_core.sim.onboard import Agents

    params = _params(rec)
    stamps = sorted({t for per in rec.odom.values() for t in per})
    ids = sorted(c for c in rec.odom if c != TARGET)
    col = {rid: a for a, rid in enumerate(ids)}
    est = np.full((len(stamps), len(ids), 3), np.nan)
    hyp = np.full((len(stamps), len(ids)), np.nan)
    cooperating = TARGET in rec.odom
    agents = Agents(params, np.random.default_rng(0),  # no ray casting, no noise to draw
                    target=None if cooperating else params.target)
    where = agents.pose_in_target_frame if cooperating else agents.pose_about_silent_target
    present: dict[int, NDArray[np.float64]] = {}
    for k, t_ns in enumerate(stamps):
        now = [c for c in ids + [TARGET] if t_ns in rec.odom.get(c, {})]
        for c in [c for c in present if c not in now]:
            del present[c]
            if c != TARGET:
                agents.leave(c)
        moved = [c for c in now if c in present]
        if moved:
            before = np.array([present[c] for c in moved])
            after = np.array([rec.odom[c][t_ns] for c in moved])
            agents.read_odometry(moved, relative_pose(before, after))
        for c in now:
            if c not in present and c != TARGET:
                agents.join(c)
            present[c] = rec.odom[c][t_ns]
        scanning = [c for c in now if t_ns in rec.scans.get(c, {})]
        if scanning:
            agents.read_scans(scanning, np.array([rec.scans[c][t_ns] for c in scanning]))
        hears = ~np.eye(len(now), dtype=bool)
        agents.exchange(k, now, now, hears)
        if scanning:
            agents.localize()
        if not cooperating:
            agents.identify(bool(scanning))
        robots = [c for c in now if c != TARGET]
        for rid in robots:
            q = where(rid)
            if q is not None:
                est[k, col[rid]] = polar_of_pose(q)
        hyp[k, [col[r] for r in robots]] = agents.hypothesis_counts(robots)
    return Estimates(np.array(stamps, dtype=np.int64) / 1e9, ids, est, hyp, cooperating)


def localize_bag(bag: str | os.PathLike, out_dir: str | os.PathLike
                 ) -> tuple[Path, Path, Estimates]:
    """Localize ``bag`` and write ``out_dir/estimates.npz`` (``t``, ``ids``,
    ``est_polar``, ``hypotheses`` as in ``run.npz``) and ``out_dir/estimates.json`` (the
    bag, the parameters' source, the radio assumed)."""
    out = Path(out_dir)
    problems = [f"output folder {str(out)!r} exists and is not a directory"] \
        if out.exists() and not out.is_dir() else []
    rec = load_reporting(lambda: read_recording(bag), problems)
    est = localize(rec)
    npz = write_atomic(out / "estimates.npz", lambda fh: np.savez_compressed(
        fh, t=est.t, ids=np.array(est.ids), est_polar=est.est_polar,
        hypotheses=est.hypotheses))
    info: dict[str, Any] = {
        "bag": str(bag), "ids": est.ids, "steps": len(est.t),
        "parameters": "the bag's scenario" if rec.scenario else "defaults, laser from scans",
        "radio": "ideal: every carrier holds every other's news in the step it is sent",
        "target": "cooperating: phases in the target's axes" if est.cooperating else
        "silent: phases in each robot's odometric axes (its body at its first odometry)",
        "arrays": {"t": [len(est.t)], "est_polar": list(est.est_polar.shape),
                   "hypotheses": list(est.hypotheses.shape)},
    }
    radio = (rec.scenario or {}).get("radio") or {}
    if radio.get("loss") or radio.get("delay"):
        info["radio_differs"] = ("the recorded run's radio lost or delayed messages; "
                                 "these estimates assume the ideal radio")
    js = write_json_atomic(out / "estimates.json", info)
    return npz, js, est
