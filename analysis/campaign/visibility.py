"""Why a robot that (re)joins a campaign run does not localize: the view at its join.

A filter starts from a registration of the two carriers' scans, so a robot has its own
filter on the target only when it and the target see each other; without one it localizes
through a teammate it has a filter on (:mod:`encircle_core.localization.chaining`), which
needs it and that teammate to see each other (docs/architecture.md, "Campaigns at scale").
The cases below are the view with the target only: a run without that mutual view
recovers when the robot meets a teammate instead. :func:`join_view` says, for a run whose
fault puts a robot in by a join event, whether at that moment the target is inside the
robot's laser sector and the robot inside the target's (the scenario's laser: range and
field of view; the target's heading is 0), and :func:`view_table` counts a campaign's
runs and failures per case.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from analysis.campaign.runner import Task, injected
from encircle_core.sensing.perception import PerceptionSet
from encircle_core.sim.scenario_checks import target_at
from encircle_core.sim.sensing_config import agent_params

CASES = ("each sees the other", "only the target sees the robot",
         "only the robot sees the target", "neither sees the other")
"""The four cases of :func:`join_view`, in the order the tables list them."""


def join_view(task: Task) -> tuple[bool, bool] | None:
    """``(robot sees target, target sees robot)`` at the first join event of ``task``'s
    run, or None when its fault adds no join."""
    inj, sc = injected(task)
    if inj.robot is None:
        return None
    joins = [e for e in sc.events if e.kind == "join" and e.robot == inj.robot]
    if not joins:
        return None
    event = joins[0]
    pose = event.pose if event.pose is not None else next(
        r.pose for r in sc.robots if r.id == inj.robot)
    laser = agent_params(sc.localization).laser
    sector = PerceptionSet(radius=laser.max_range, half_angle=laser.fov / 2,
                           min_range=laser.min_range)
    tx, ty = target_at(sc.target.position, sc.target.waypoints, event.time)
    x, y, heading = pose
    distance = float(np.hypot(tx - x, ty - y))
    toward_target = float(np.arctan2(ty - y, tx - x))
    robot_sees = bool(sector.contains_polar(distance, toward_target - heading))
    target_sees = bool(sector.contains_polar(distance, toward_target + np.pi))
    return robot_sees, target_sees


def case_of(view: tuple[bool, bool]) -> str:
    """The :data:`CASES` entry of a :func:`join_view` answer."""
    robot_sees, target_sees = view
    if robot_sees and target_sees:
        return CASES[0]
    if target_sees:
        return CASES[1]
    return CASES[2] if robot_sees else CASES[3]


def view_table(tasks: Sequence[Task], rows: Sequence[dict[str, Any]]
               ) -> list[tuple[str, int, int]]:
    """``(case, runs, failed)`` per :data:`CASES` entry that occurs, for a campaign's
    tasks and their rows (same order); empty when its fault adds no join."""
    counts: dict[str, list[int]] = {}
    for task, row in zip(tasks, rows, strict=True):
        view = join_view(task)
        if view is None:
            return []
        c = counts.setdefault(case_of(view), [0, 0])
        c[0] += 1
        c[1] += not row["success"]
    return [(case, *counts[case]) for case in CASES if case in counts]
