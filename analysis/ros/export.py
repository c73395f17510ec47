"""``encircle export``: a run as a ROS 2 bag (topics, frames and units in
docs/architecture.md, "ROS 2 bags", and :mod:`analysis.ros.messages`).

From ``run.npz``, at its recorded steps: ``/tf`` (``world -> robot_<id>/base_link``, the
true poses, and ``world -> target``), ``/robot_<id>/cmd_vel``, ``/robot_<id>/target_estimate``
and ``/robot_<id>/reference``, skipping NaN samples (robot absent, no estimate). A laser run
adds what the sensors read, recorded by re-running it (:func:`analysis.ros.record.replay`):
``/robot_<id>/scan`` and ``/target/scan`` at every scan, ``/robot_<id>/odom`` and
``/target/odom`` (noisy odometry, what the localizers used) at every control step.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from analysis.ros import messages as msg
from analysis.ros.bagfile import load_reporting, require_rosbags, target_problems, write_bag
from analysis.ros.record import SensorRecord, replay
from encircle_core.sim.agent import TARGET, twist_of_reading
from encircle_core.sim.run import Run, load_run

__all__ = ["SCENARIO_TOPIC", "Exported", "export_run", "run_messages", "step_ns"]

SCENARIO_TOPIC = "/encircle/scenario"
"""One ``std_msgs/msg/String`` at the first stamp: the scenario as run, as JSON (a topic,
not the bag's metadata, so that a bare ``.mcap`` or ``.db3`` file still carries it)."""


class Exported(NamedTuple):
    """What :func:`export_run` wrote."""

    path: Path
    messages: dict[str, int]
    """Messages per topic."""


def step_ns(run: Run) -> int:
    """The control period in whole nanoseconds (stamps are ``k * step_ns``)."""
    return int(round(run.scenario.dt * 1e9))


def export_run(run_dir: str | os.PathLike, out: str | os.PathLike, fmt: str = "mcap"
               ) -> Exported:
    """Write the run in ``run_dir`` as the ROS 2 bag ``out`` (format ``mcap`` or
    ``sqlite3``); the scenario as run goes on :data:`SCENARIO_TOPIC`, so that
    :mod:`analysis.ros.localize` uses its parameters.

    Raises
    ------
    ConfigError
        For a missing or unreadable run, a laser run that no longer replays, a bad
        ``out`` or ``fmt``.
    """
    require_rosbags()
    # the output checked before a re-run that may take a while
    run = load_reporting(lambda: load_run(run_dir), target_problems(out, fmt))
    record = replay(run, str(run_dir)) if run.localization == "laser" else None
    counts: dict[str, int] = {}

    def counted() -> Iterator[tuple[str, str, int, Any]]:
        for item in run_messages(run, record):
            counts[item[0]] = counts.get(item[0], 0) + 1
            yield item

    path = write_bag(out, fmt, counted())
    return Exported(path, counts)


def _rid(c: int) -> int | None:
    return None if c == TARGET else c


def run_messages(run: Run, record: SensorRecord | None
                 ) -> Iterator[tuple[str, str, int, Any]]:
    """``(topic, type, stamp [ns], message)`` of the run, in time order (the module
    notes say which)."""
    a, ids = run.arrays, list(run.ids)
    every, dt_ns = run.scenario.record_every, step_ns(run)
    text = json.dumps(run.scenario.model_dump(mode="json"), allow_nan=False)
    per_step: dict[int, list[tuple[str, str, int, Any]]] = {
        0: [(SCENARIO_TOPIC, msg.STRING, 0, msg.text(text))]}
    for s in range(len(a["t"])):
        k = s * every
        per_step.setdefault(k, []).extend(_sample(a, s, ids, k * dt_ns))
    if record is not None:
        _sensors(run, record, dt_ns, per_step)
    for k in sorted(per_step):
        yield from per_step[k]


def _sample(a: dict[str, np.ndarray], s: int, ids: list[int], t_ns: int
            ) -> Iterator[tuple[str, str, int, Any]]:
    """The messages of recorded sample ``s``."""
    children = [(msg.robot_frame(rid), a["pose"][s, c]) for c, rid in enumerate(ids)
                if np.all(np.isfinite(a["pose"][s, c]))]
    children.append(("target", np.array([*a["target"][s], 0.0])))
    yield "/tf", msg.TF, t_ns, msg.transforms(t_ns, children)
    for c, rid in enumerate(ids):
        if np.all(np.isfinite(a["cmd"][s, c])):
            yield (msg.robot_topic(rid, "cmd_vel"), msg.TWIST, t_ns,
                   msg.twist(*a["cmd"][s, c]))
        if np.all(np.isfinite(a["est_polar"][s, c])):
            yield (msg.robot_topic(rid, "target_estimate"), msg.ESTIMATE, t_ns,
                   msg.target_estimate(t_ns, rid, a["est_polar"][s, c]))
        if np.all(np.isfinite(a["ref"][s, c])):
            yield (msg.robot_topic(rid, "reference"), msg.REFERENCE, t_ns,
                   msg.reference(t_ns, *a["ref"][s, c]))


def _sensors(run: Run, record: SensorRecord, dt_ns: int,
             per_step: dict[int, list[tuple[str, str, int, Any]]]) -> None:
    """Scans and odometry of every carrier, by step."""
    from encircle_core.sim.sensing_config import agent_params

    laser = agent_params(run.scenario.localization).laser
    geometry = (-laser.fov / 2, laser.fov / 2, laser.period, laser.min_range,
                laser.max_range)
    for k, carriers, ranges in record.scan_log:
        t_ns = k * dt_ns
        out = per_step.setdefault(k, [])
        for c, r in zip(carriers, ranges, strict=True):
            out.append((msg.robot_topic(_rid(c), "scan"), msg.SCAN, t_ns,
                        msg.laser_scan(t_ns, msg.robot_frame(_rid(c)), r, *geometry)))
    for (k, c), (pose, step) in sorted(record.odom.items()):
        t_ns = k * dt_ns
        per_step.setdefault(k, []).append(
            (msg.robot_topic(_rid(c), "odom"), msg.ODOM, t_ns,
             msg.odometry(t_ns, _rid(c), pose, twist_of_reading(step, run.scenario.dt))))
