"""The scenario's cross-field checks: planner version keys, robots, events, placement.

They read the raw mapping through a :class:`Reader`, which refuses (:class:`Skip`) a
value that a field error concerns, so that each check runs in the same pass as the field
validation, on whatever is valid, and a value reported once is not reported again through
its consequences (docs/architecture.md, "Configuration"). Each returns one line per problem.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from pydantic import BaseModel

from encircle_core.control.exosystems import PLANNER_NEEDS, version_problems
from encircle_core.sim.scenario_problems import Loc, PathNames, element_model
from encircle_core.sim.sensing_config import SECTION_RULES, section_rule_problems

__all__ = ["FORCING_OLD_NAME", "PLANNER_KEY_VERSION", "PLANNER_NEEDS", "Reader", "Skip",
           "cross_field_problems", "foreign_planner_keys", "forcing_named", "planner_problems",
           "target_at", "target_problems"]

# The version each version-specific key belongs to (forcing: the terms of Eq. (6)).
PLANNER_KEY_VERSION = {"Omega": 1, "s": 2, "K_Omega": 3, "forcing": 3}
#: The forcing's older key, which scenario files keep using (read as ``forcing``).
FORCING_OLD_NAME = "xi"


def forcing_named(data: Any) -> tuple[Any, list[str]]:
    """The scenario mapping ``data`` with ``planner.xi`` renamed ``planner.forcing`` (the
    forcing terms' older key, which files keep using), and a problem line when both keys
    are given different terms (an empty ``forcing``, as a dumped scenario holds, gives way
    to ``xi``)."""
    planner = data.get("planner") if isinstance(data, dict) else None
    if not isinstance(planner, dict) or FORCING_OLD_NAME not in planner:
        return data, []
    if planner.get("forcing") not in (None, {}, planner[FORCING_OLD_NAME]):
        return data, ["planner: forcing and xi are one key (xi its older name); give one"]
    planner = {("forcing" if k == FORCING_OLD_NAME else k): v for k, v in planner.items()
               if k != "forcing"}
    return {**data, "planner": planner}, []


class Skip(Exception):
    """A value a check reads is invalid (a field error reports it): the check is skipped."""


class Reader:
    """Valid values of a raw scenario mapping ``data`` (validated against ``root``).

    ``reader("robots", 2, "pose")`` is the value at that path, or the schema's default when
    the key is absent; it raises :class:`Skip` when a location of ``bad`` (the field
    errors) lies on the path or inside the value, or the path does not exist.
    """

    def __init__(self, data: dict[str, Any], bad: set[Loc], root: type[BaseModel]) -> None:
        self.data, self.bad, self.root = data, bad, root
        self.inside_bad = {loc[:i] for loc in bad for i in range(len(loc))}
        self.names = PathNames(data)
        self._each: dict[tuple[Any, ...], list[Any] | None] = {}

    def __call__(self, *path: Any) -> Any:
        if path in self.inside_bad:  # an error inside the value
            raise Skip
        return self._unblocked(path)

    def _unblocked(self, path: tuple[Any, ...]) -> Any:
        """The value at ``path`` when no error lies on the path itself (errors inside the
        value are allowed)."""
        if any(path[:i] in self.bad for i in range(len(path) + 1)):
            raise Skip
        return self._walk(path)

    def count(self, *path: Any) -> int:
        """The length of the list at ``path`` (its items may hold errors of their own)."""
        value = self._unblocked(path)
        if not isinstance(value, list):
            raise Skip
        return len(value)

    def each(self, path: tuple[Any, ...], key: str) -> list[Any]:
        """``key`` of every item of the list at ``path``; :class:`Skip` when one is invalid
        (remembered: several checks read the robots' ids)."""
        if (path, key) not in self._each:
            try:
                self._each[path, key] = [self(*path, k, key) for k in range(self.count(*path))]
            except Skip:
                self._each[path, key] = None
        found = self._each[path, key]
        if found is None:
            raise Skip
        return found

    def _walk(self, path: Sequence[Any]) -> Any:
        node: Any = self.data
        model: Any = self.root
        for part in path:
            if isinstance(part, int):
                if not isinstance(node, list) or not 0 <= part < len(node):
                    raise Skip
                node = node[part]
                continue
            fields = getattr(model, "model_fields", {})
            if not isinstance(node, dict) or part not in fields:
                raise Skip
            field = fields[part]
            model = _field_model(model, part)
            if part in node:
                node = node[part]
            elif field.is_required():
                raise Skip
            else:
                node = field.get_default(call_default_factory=True)
                if isinstance(node, BaseModel):
                    node = node.model_dump(mode="python")
        return node


@functools.cache
def _field_model(model: type[BaseModel], name: str) -> Any:
    """The pydantic model of ``model``'s field ``name`` (None for a plain value)."""
    return element_model(model.model_fields[name].annotation)


def _guarded(check: Callable[..., list[str]], *args: Any) -> list[str]:
    try:
        return check(*args)
    except Skip:
        return []


def cross_field_problems(read: Reader, *, late_events_ok: bool = True) -> list[str]:
    """Every cross-field problem of the scenario ``read`` reads, one line each; an event
    after the scenario's duration is one unless ``late_events_ok``."""
    lines = planner_problems(read) + target_problems(read)
    lines += _guarded(_forcing_robots, read)
    n_robots = _guarded(lambda: [read.count("robots")])
    for k in range(n_robots[0] if n_robots else 0):
        lines += _guarded(_robot_own_gains, read, k)
    lines += _guarded(_duplicate_ids, read)
    lines += _guarded(_none_active, read)
    n_events = _guarded(lambda: [read.count("events")])
    for k in range(n_events[0] if n_events else 0):
        lines += _guarded(_event_pose_kind, read, k)
        lines += _guarded(_event_robot_known, read, k)
        if not late_events_ok:
            lines += _guarded(_event_in_time, read, k)
    lines += _guarded(_event_sequence, read)
    lines += _guarded(_placement, read)
    for section in SECTION_RULES:
        lines += _guarded(_sensing_rule, read, section)
    return lines


def _sensing_rule(read: Reader, section: str) -> list[str]:
    """The rule across fields of ``localization.<section>``, the dataclass's own, on the
    keys given and the defaults of those left out."""
    keys = SECTION_RULES[section][0]
    return section_rule_problems(section, {k: read("localization", section, k) for k in keys})


def planner_problems(read: Reader) -> list[str]:
    """Planner keys by version: the key the version needs, keys of other versions, a
    nonzero Omega (Version 1) and a nonzero forcing term (Version 3)."""
    planner = read.data.get("planner")
    foreign = foreign_planner_keys(planner.get("version", 1), planner) \
        if isinstance(planner, dict) else []
    return (_guarded(_planner_version, read) + foreign
            + _guarded(_planner_forcing, read))


def foreign_planner_keys(version: Any, planner: dict[str, Any]) -> list[str]:
    """One line per key of ``planner`` that belongs to another version than ``version``
    (a key set to None, or forcing to {}, counts as absent)."""
    if isinstance(version, bool) or not isinstance(version, int) or \
            version not in PLANNER_NEEDS:  # an unhashable version (a list) is no version
        return []
    return [f"planner.{key} does not apply to Version {version} (only to Version {owner}); "
            f"remove it" for key, owner in PLANNER_KEY_VERSION.items()
            if owner != version and planner.get(key) not in (None, {})]


def _planner_version(read: Reader) -> list[str]:
    """The key the version needs and Omega's sign (the checks :class:`PlannerGains` runs
    when built in Python, :func:`~encircle_core.control.exosystems.version_problems`)."""
    version = read("planner", "version")
    return version_problems(version, {PLANNER_NEEDS[version]: read("planner",
                                                                  PLANNER_NEEDS[version])})


def _planner_forcing(read: Reader) -> list[str]:
    if read("planner", "version") == 3 and not any(read("planner", "forcing").values()):
        return ["Version 3 needs a nonzero term in planner.forcing (with every forcing "
                "term 0 the reference stops and the DFL is singular)"]
    return []


def target_problems(read: Reader) -> list[str]:
    """The target's waypoint times increase strictly."""
    try:
        wps = read("target", "waypoints")
    except Skip:
        return []
    times = [] if wps is None else [w[0] for w in wps]
    if wps is not None and (not times or any(b <= a for a, b in itertools.pairwise(times))):
        return ["target.waypoints times must be strictly increasing"]
    return []


def _ids(read: Reader) -> list[int]:
    return read.each(("robots",), "id")


def _forcing_robots(read: Reader) -> list[str]:
    known = set(_ids(read))
    out = []
    for key in read("planner", "forcing"):
        try:
            rid = int(key)
        except (TypeError, ValueError):
            continue
        if rid not in known:
            out.append(f"planner.forcing names robot {rid}, which is not in robots")
    return out


def _robot_own_gains(read: Reader, k: int) -> list[str]:
    own = read("robots", k, "planner")
    if own is None:
        return []
    omega = read("robots", k, "planner", "Omega")
    where = f"{read.names.robot(k)}.planner.Omega"
    if omega == 0:
        return [f"{where} must be nonzero"]
    if omega is not None and read("planner", "version") != 1:
        return [f"{where} applies to Version 1 only"]
    return []


def _duplicate_ids(read: Reader) -> list[str]:
    uses = Counter(rid for rid in _guarded_each(read, ("robots",), "id") if rid is not None)
    return [f"robot id {rid} is used twice" for rid in sorted(r for r, n in uses.items()
                                                               if n > 1)]


def _guarded_each(read: Reader, path: tuple[Any, ...], key: str) -> list[Any]:
    """``key`` of every item of the list at ``path``, None where an item's is invalid."""
    out = []
    for k in range(read.count(*path)):
        try:
            out.append(read(*path, k, key))
        except Skip:
            out.append(None)
    return out


def _none_active(read: Reader) -> list[str]:
    return [] if any(read.each(("robots",), "active")) else ["no robot is active at t = 0"]


def _event_pose_kind(read: Reader, k: int) -> list[str]:
    if read("events", k, "pose") is not None and read("events", k, "kind") != "join":
        return [f"events[{k}]: only a join event takes a pose"]
    return []


def _event_robot_known(read: Reader, k: int) -> list[str]:
    robot = read("events", k, "robot")
    if robot not in set(_ids(read)):
        return [f"events[{k}].robot: robot {robot} is not in robots"]
    return []


def _event_in_time(read: Reader, k: int) -> list[str]:
    t, duration = read("events", k, "time"), read("duration")
    if t > duration:
        return [f"events[{k}].time: t={t:g} s is after the scenario's duration "
                f"({duration:g} s); the run would end before it"]
    return []


def _events_in_order(read: Reader) -> list[tuple[float, str, int, int]]:
    """``(time, kind, robot, index)`` of every event, by time (ties in file order)."""
    n = read.count("events")
    rows = [(read("events", k, "time"), read("events", k, "kind"),
             read("events", k, "robot"), k) for k in range(n)]
    return sorted(rows, key=lambda row: (row[0], row[3]))


def _event_sequence(read: Reader) -> list[str]:
    """Joins of robots not taking part, kidnaps of robots taking part, every inactive robot
    joining (events for unknown robots are reported on their own)."""
    active = dict(zip(_ids(read), read.each(("robots",), "active"), strict=True))
    joined: set[int] = set()
    out = []
    for t, kind, robot, _ in _events_in_order(read):
        if robot not in active:
            continue
        if kind == "join":
            if active[robot] or robot in joined:
                out.append(f"robot {robot} joins at t={t} but is already taking part")
            joined.add(robot)
            active[robot] = True
        elif not active[robot]:
            out.append(f"robot {robot} is kidnapped at t={t} but is not taking part then")
        else:
            active[robot] = False
    starts = dict(zip(_ids(read), read.each(("robots",), "active"), strict=True))
    out += [f"robot {rid} is inactive and never joins" for rid, on in starts.items()
            if not on and rid not in joined]
    return out


def target_at(position: Sequence[float], waypoints: Sequence[Sequence[float]] | None,
              t: float) -> tuple[float, float]:
    """The target's position at time ``t``: static at ``position``, or piecewise-linear
    through ``waypoints`` ``[t, x, y]`` and held at the last one."""
    if not waypoints:
        return position[0], position[1]
    if t <= waypoints[0][0]:
        return waypoints[0][1], waypoints[0][2]
    for (t0, x0, y0), (t1, x1, y1) in itertools.pairwise(waypoints):
        if t <= t1:
            w = (t - t0) / (t1 - t0)
            return x0 + w * (x1 - x0), y0 + w * (y1 - y0)
    return waypoints[-1][1], waypoints[-1][2]


def _placement(read: Reader) -> list[str]:
    """Robots at least a body diameter from the target (at the time they appear) and from
    each other (at their start poses)."""
    body = read("robot", "body_diameter")
    if read("target", "waypoints") is not None and target_problems(read):
        return []
    position, waypoints = read("target", "position"), read("target", "waypoints")
    out = []
    for k in range(read.count("events")):
        try:
            pose, t = read("events", k, "pose"), read("events", k, "time")
        except Skip:
            continue
        if pose is not None:
            tx, ty = target_at(position, waypoints, t)
            d = math.hypot(pose[0] - tx, pose[1] - ty)
            if d < body:
                out.append(f"robot {read('events', k, 'robot')} joins on the target at t={t} "
                           f"({d:.3g} m from it; body diameter {body} m)")
    joins: dict[int, float] = {}
    for t, kind, robot, _ in _guarded_rows(read):
        if kind == "join":
            joins.setdefault(robot, t)
    poses, ids = [], []
    for k in range(read.count("robots")):
        try:
            pose, rid, on = (read("robots", k, "pose"), read("robots", k, "id"),
                             read("robots", k, "active"))
        except Skip:
            continue
        poses.append(pose)
        ids.append(rid)
        tx, ty = target_at(position, waypoints, 0.0 if on else joins.get(rid, 0.0))
        d = math.hypot(pose[0] - tx, pose[1] - ty)
        if d < body:
            out.append(f"robot {rid} is on the target ({d:.3g} m from it; at least the body "
                       f"diameter {body} m is needed)")
    return out + _overlaps(ids, poses, body)


def _guarded_rows(read: Reader) -> list[tuple[float, str, int, int]]:
    try:
        return _events_in_order(read)
    except Skip:
        return []


def _overlaps(ids: list[int], poses: list[list[float]], body: float) -> list[str]:
    """One line per pair of start poses closer than ``body`` (pairs in list order)."""
    if len(poses) < 2:
        return []
    xy = np.asarray(poses, dtype=float)[:, :2]
    out = []
    for i in range(len(xy) - 1):  # one row of pairs at a time: memory linear in the team
        d = np.hypot(*(xy[i + 1:] - xy[i]).T)
        for j in np.flatnonzero(d < body):
            out.append(f"robots {ids[i]} and {ids[i + 1 + j]} are on each other "
                       f"({d[j]:.3g} m apart; body diameter {body} m)")
    return out
