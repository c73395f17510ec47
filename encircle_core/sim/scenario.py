"""Scenarios: YAML files validated into typed, frozen configuration.

Problems are reported as a :class:`~encircle_core.errors.ConfigError` whose message has one
line per problem (all of them, up to :data:`MAX_PROBLEMS`), each naming the offending key
and, when short, its value; an unknown key comes with the nearest known one. Planner keys
of another version (``Omega`` under Version 2, ...) are problems too, not silently kept.
Texts are size- and alias-capped before they are built. Built-in scenarios are the YAML
files in ``encircle_core/sim/scenarios/``.
"""

from __future__ import annotations

import difflib
import itertools
import math
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from encircle_core.control.dfl import TrackerGains
from encircle_core.control.exosystems import PlannerGains
from encircle_core.control.unicycle import RobotParams
from encircle_core.errors import ConfigError
from encircle_core.sim.builtin import builtin_names, builtin_text
from encircle_core.sim.sensing_config import BurstConfig, LocalizationConfig, WorldConfig

__all__ = ["GAIN_NAMES", "Scenario", "builtin_names", "builtin_text", "load_scenario",
           "parse_scenario", "scenario_from_dict"]

#: Gains by their scenario names, and the section that holds each
#: (:meth:`Scenario.with_gains`).
GAIN_NAMES: dict[str, str] = {"K_rho": "planner", "K_phi": "planner", "Omega": "planner",
                              "s": "planner", "K_Omega": "planner", "Kp": "tracker",
                              "Kd": "tracker", "xi_min": "tracker"}

Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]

MAX_SCENARIO_BYTES = 128 * 1024
"""Longest scenario text accepted (a scenario of 2000 robots fits; the worst text under
it is refused in under 2 s on a 2-core machine at load 11, most of it libyaml's parse)."""
MAX_YAML_NODES = 20_000
"""Most YAML nodes a scenario may expand to, aliases followed (refuses "billion laughs";
a robot takes 8 nodes)."""
MAX_YAML_DEPTH = 32
"""Deepest nesting of YAML collections accepted (a scenario needs 4)."""
MAX_PROBLEMS = 20
"""Most problems listed for one scenario (the last line says how many more there are)."""
# libyaml's loader when PyYAML has it (about 5 times faster); the same documents either way.
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    def model_copy(self, *, update: dict[str, Any] | None = None,
                   deep: bool = False) -> Any:
        """A copy; with ``update``, validated like a loaded model (pydantic's own
        ``model_copy`` would accept ``K_phi=-5`` silently). Raises :class:`ConfigError`."""
        if not update:
            return super().model_copy(deep=deep)
        data = self.model_dump(mode="python")
        data.update(update)
        try:
            return type(self).model_validate(data)
        except ValidationError as exc:
            name = type(self).__name__
            raise ConfigError("\n".join(f"{name}: {p}" for p in _problems(exc, data))) from None


# The key each planner version needs (Eqs. (3), (4), (5)-(6)), and the version each
# version-specific key belongs to (xi: the forcing terms of Eq. (6)).
_PLANNER_NEEDS = {1: "Omega", 2: "s", 3: "K_Omega"}
_PLANNER_KEY_VERSION = {"Omega": 1, "s": 2, "K_Omega": 3, "xi": 3}



def _foreign_planner_keys(version: Any, planner: dict[str, Any]) -> list[str]:
    """One line per key of ``planner`` that belongs to another version than ``version``
    (a key set to None, or xi to {}, counts as absent)."""
    if isinstance(version, bool) or not isinstance(version, int) or \
            version not in _PLANNER_NEEDS:  # an unhashable version (a list) is no version
        return []
    return [f"planner.{key} does not apply to Version {version} (only to Version {owner}); "
            f"remove it" for key, owner in _PLANNER_KEY_VERSION.items()
            if owner != version and planner.get(key) not in (None, {})]


class PlannerConfig(_Model):
    """Exosystem of Section 4 (see :class:`encircle_core.control.exosystems.PlannerGains`)."""

    version: Literal[1, 2, 3] = 1
    R: Pos
    K_rho: Pos
    K_phi: Pos
    Omega: float | None = None
    s: Pos | None = None
    K_Omega: Pos | None = None
    xi: dict[Annotated[int, Field(strict=False)], float] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _version_fields(self) -> PlannerConfig:
        v = self.version
        problems = []
        need = _PLANNER_NEEDS[v]
        if getattr(self, need) is None:
            problems.append(f"Version {v} needs planner.{need}")
        problems += _foreign_planner_keys(v, self.model_dump())
        if v == 1 and self.Omega == 0:
            problems.append("planner.Omega must be nonzero (a standing reference makes "
                            "the DFL tracker singular)")
        if v == 3 and not any(self.xi.values()):
            problems.append("Version 3 needs a nonzero forcing term in planner.xi (with "
                            "all xi_i = 0 the reference stops and the DFL is singular)")
        if problems:
            raise ValueError("\n".join(problems))  # one line per problem (see _problems)
        return self

    def gains(self) -> PlannerGains:
        return PlannerGains(self.version, self.R, self.K_rho, self.K_phi, self.Omega,
                            self.s, self.K_Omega)


class TrackerConfig(_Model):
    """DFL gains (:class:`encircle_core.control.dfl.TrackerGains`)."""

    Kp: Pos = 1.0
    Kd: Pos = 2.0
    xi_min: Pos = 0.005

    def gains(self) -> TrackerGains:
        return TrackerGains(self.Kp, self.Kd, self.xi_min)


class RobotConfig(_Model):
    """Khepera III-class hardware (:class:`encircle_core.control.unicycle.RobotParams`)."""

    wheel_base: Pos = 0.089
    max_wheel_speed: Pos = 0.3
    body_diameter: Pos = 0.13

    def params(self) -> RobotParams:
        return RobotParams(self.wheel_base, self.max_wheel_speed, self.body_diameter)


class RadioConfig(_Model):
    """Communication set D_c: a disc of ``range`` metres; ``multihop`` relays within a
    connected component. ``loss``: probability that a message is lost (per receiver and
    sender, each control step), optionally in Gilbert-Elliott ``burst``s; ``delay``: its
    latency [s]; ``timeout``: a sender is forgotten when its last message arrived longer
    ago than this [s] (default: 0 without loss, a sender counts in the steps its messages
    arrive; 1 s with loss). See :mod:`encircle_core.sim.phase_radio`."""

    range: Pos = 3.0
    multihop: bool = True
    loss: Annotated[float, Field(ge=0, lt=1)] = 0.0
    delay: NonNeg = 0.0
    burst: BurstConfig | None = None
    timeout: NonNeg | None = None

    @property
    def ideal(self) -> bool:
        """No loss and no delay: every message arrives in the step it is sent."""
        return self.loss == 0 and self.delay == 0 and self.burst is None

    def timeout_s(self) -> float:
        """The timeout [s] in effect (see the class notes)."""
        if self.timeout is not None:
            return self.timeout
        return 0.0 if self.loss == 0 and self.burst is None else 1.0


class TargetConfig(_Model):
    """The target: static at ``position``, or piecewise-linear through ``waypoints``
    ``[t, x, y]`` (held at the last one). ``cooperating``: it says so over the radio."""

    position: Vec2 = Field(default_factory=lambda: [0.0, 0.0])
    waypoints: list[Vec3] | None = None
    cooperating: bool = True

    @model_validator(mode="after")
    def _times_increase(self) -> TargetConfig:
        if self.waypoints is not None:
            times = [w[0] for w in self.waypoints]
            if not times or any(b <= a for a, b in itertools.pairwise(times)):
                raise ValueError("target.waypoints times must be strictly increasing")
        return self


class RobotGains(_Model):
    """Planner gains of one robot that differ from the team's (``planner``): robots that
    run their own ``K_rho``, ``K_phi`` [1/s] or ``Omega`` [rad/s, Version 1]."""

    K_rho: Pos | None = None
    K_phi: Pos | None = None
    Omega: float | None = None

    @model_validator(mode="after")
    def _nonzero(self) -> RobotGains:
        if self.Omega == 0:
            raise ValueError("Omega must be nonzero")
        return self


class RobotSpec(_Model):
    """A robot: ``id``, initial ``pose`` [x, y, theta], ``active`` at t = 0 or not (a
    robot inactive at t = 0 takes part from its ``join`` event on), and optionally its own
    ``planner`` gains (:class:`RobotGains`)."""

    id: Annotated[int, Field(ge=0)]
    pose: Vec3
    active: bool = True
    planner: RobotGains | None = None


class Event(_Model):
    """``join`` (the robot starts at its pose, or at ``pose`` [x, y, theta] when given:
    a robot put back elsewhere) or ``kidnap`` (it is removed)."""

    time: NonNeg
    kind: Literal["join", "kidnap"]
    robot: Annotated[int, Field(ge=0)]
    pose: Vec3 | None = None

    @model_validator(mode="after")
    def _pose_for_joins(self) -> Event:
        if self.pose is not None and self.kind != "join":
            raise ValueError("only a join event takes a pose")
        return self


class Scenario(_Model):
    """A whole run."""

    name: str
    description: str = ""
    duration: Pos
    dt: Pos = 0.05
    seed: Annotated[int, Field(ge=0)] = 0
    record_every: Annotated[int, Field(ge=1)] = 1
    reference_only: bool = False
    planner: PlannerConfig
    tracker: TrackerConfig = Field(default_factory=TrackerConfig)
    robot: RobotConfig = Field(default_factory=RobotConfig)
    radio: RadioConfig = Field(default_factory=RadioConfig)
    target: TargetConfig = Field(default_factory=TargetConfig)
    localization: LocalizationConfig = Field(default_factory=LocalizationConfig)
    world: WorldConfig = Field(default_factory=WorldConfig)
    robots: Annotated[list[RobotSpec], Field(min_length=1)]
    events: list[Event] = Field(default_factory=list)

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        ids = [r.id for r in self.robots]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise ValueError(f"robot id {dup[0]} is used twice")
        known = set(ids)
        for key in self.planner.xi:
            if key not in known:
                raise ValueError(f"planner.xi names robot {key}, which is not in robots")
        active = {r.id: r.active for r in self.robots}
        joined = set()
        for k, ev in enumerate(sorted(self.events, key=lambda e: e.time)):
            if ev.robot not in known:
                raise ValueError(f"event {k} ({ev.kind} at t={ev.time}) names robot "
                                 f"{ev.robot}, which is not in robots")
            if ev.kind == "join":
                if active[ev.robot] or ev.robot in joined:
                    raise ValueError(f"robot {ev.robot} joins at t={ev.time} but is "
                                     "already taking part")
                joined.add(ev.robot)
                active[ev.robot] = True
            elif not active[ev.robot]:
                raise ValueError(f"robot {ev.robot} is kidnapped at t={ev.time} but is "
                                 "not taking part then")
            else:
                active[ev.robot] = False
        if not any(r.active for r in self.robots):
            raise ValueError("no robot is active at t = 0")
        for r in self.robots:
            if r.planner is not None and r.planner.Omega is not None \
                    and self.planner.version != 1:
                raise ValueError(f"robot {r.id}: planner.Omega applies to Version 1 only")
        for r in self.robots:
            if not r.active and r.id not in joined:
                raise ValueError(f"robot {r.id} is inactive and never joins")
        self._check_placement()
        return self

    def _check_placement(self) -> None:
        body = self.robot.body_diameter
        for e in self.events:
            if e.pose is not None:
                tx, ty = self.target_position(e.time)
                d = math.hypot(e.pose[0] - tx, e.pose[1] - ty)
                if d < body:
                    raise ValueError(f"robot {e.robot} joins on the target at t={e.time} "
                                     f"({d:.3g} m from it; body diameter {body} m)")
        joins = {e.robot: e.time for e in self.events if e.kind == "join"}
        for r in self.robots:
            tx, ty = self.target_position(joins.get(r.id, 0.0))
            d = math.hypot(r.pose[0] - tx, r.pose[1] - ty)
            if d < body:
                raise ValueError(f"robot {r.id} is on the target ({d:.3g} m from it; "
                                 f"at least the body diameter {body} m is needed)")
        for a, b in itertools.combinations(self.robots, 2):
            d = math.hypot(a.pose[0] - b.pose[0], a.pose[1] - b.pose[1])
            if d < body:
                raise ValueError(f"robots {a.id} and {b.id} are on each other ({d:.3g} m "
                                 f"apart; body diameter {body} m)")

    def replace(self, **updates: Any) -> Scenario:
        """A new scenario with top-level keys replaced, validated like a loaded one.

        Raises
        ------
        ConfigError
            When the result is not a valid scenario (one line naming the key and value).
        """
        data = self.model_dump(mode="python")
        data.update(updates)
        return scenario_from_dict(data, origin=self.name)

    def with_gains(self, **gains: float) -> Scenario:
        """A new validated scenario with planner or tracker gains replaced.

        Parameters
        ----------
        **gains
            By their scenario names: ``K_rho``, ``K_phi``, ``Omega``, ``s``, ``K_Omega``
            (planner, Eqs. (2)-(6)), ``Kp``, ``Kd``, ``xi_min`` (DFL tracker).

        Raises
        ------
        ConfigError
            For an unknown gain name, or a value the scenario does not accept (a
            non-positive gain, NaN, a wrong type); the message names it.

        Examples
        --------
        >>> import encircle_core as ec
        >>> ec.load_scenario("paper-fig4").with_gains(K_phi=0.2).planner.K_phi
        0.2
        """
        data = self.model_dump(mode="python")
        for name, value in gains.items():
            section = GAIN_NAMES.get(name)
            if section is None:
                close = difflib.get_close_matches(name, GAIN_NAMES, n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                raise ConfigError(f"unknown gain {name!r}{hint}; gains are "
                                  f"{', '.join(GAIN_NAMES)}")
            data[section][name] = value
        return scenario_from_dict(data, origin=self.name)

    def robot_gains(self, ids: list[int]) -> PlannerGains:
        """The planner gains with the robots' own (``robots[].planner``) as ``(N,)`` arrays
        in the column order ``ids``; the team's scalars when no robot has its own."""
        g = self.planner.gains()
        own = {r.id: r.planner for r in self.robots if r.planner is not None}
        if not own:
            return g
        per = {}
        for name in ("K_rho", "K_phi", "Omega"):
            if any(getattr(p, name) is not None for p in own.values()):
                team = getattr(g, name)
                per[name] = np.array([team if own.get(i) is None or getattr(own[i], name)
                                      is None else getattr(own[i], name) for i in ids])
        return g.per_robot(**per)

    def target_position(self, t: float) -> tuple[float, float]:
        """The target's position at time ``t``."""
        wps = self.target.waypoints
        if not wps:
            return self.target.position[0], self.target.position[1]
        if t <= wps[0][0]:
            return wps[0][1], wps[0][2]
        for (t0, x0, y0), (t1, x1, y1) in itertools.pairwise(wps):
            if t <= t1:
                w = (t - t0) / (t1 - t0)
                return x0 + w * (x1 - x0), y0 + w * (y1 - y0)
        return wps[-1][1], wps[-1][2]




def parse_scenario(text: str, origin: str = "<string>") -> Scenario:
    """Validate YAML text into a :class:`Scenario`.

    Texts over :data:`MAX_SCENARIO_BYTES`, documents whose aliases expand to more than
    :data:`MAX_YAML_NODES` nodes ("billion laughs") and documents nested deeper than
    :data:`MAX_YAML_DEPTH` are refused before they are built.
    """
    if len(text) > MAX_SCENARIO_BYTES:
        raise ConfigError(f"{origin}: the scenario is {len(text)} characters long, more "
                          f"than the {MAX_SCENARIO_BYTES} accepted")
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is not None:
            _check_node_count(node, origin)
        data = None if node is None else loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{origin}: malformed YAML{where}: {problem}") from None
    finally:
        loader.dispose()
    if not isinstance(data, dict):
        raise ConfigError(f"{origin}: a scenario is a YAML mapping, not "
                          f"{type(data).__name__}")
    return scenario_from_dict(data, origin)


def _check_node_count(root: yaml.Node, origin: str) -> None:
    """Refuse a node graph that expands (aliases followed) to more than
    :data:`MAX_YAML_NODES` nodes, nests deeper than :data:`MAX_YAML_DEPTH`, or contains
    itself; iterative, linear in the distinct nodes."""
    size: dict[int, int] = {}
    busy: set[int] = set()
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 0, False)]
    while stack:
        node, depth, children_done = stack.pop()
        key = id(node)
        if children_done:
            busy.discard(key)
            size[key] = 1 + sum(size[id(k)] for k in _children(node))
            if size[key] > MAX_YAML_NODES:
                raise ConfigError(f"{origin}: the YAML expands to more than "
                                  f"{MAX_YAML_NODES} nodes (aliases followed); refused")
            continue
        if key in size:
            continue
        if key in busy:
            raise ConfigError(f"{origin}: the YAML contains itself (a recursive alias)")
        if depth > MAX_YAML_DEPTH:
            raise ConfigError(f"{origin}: the YAML nests deeper than {MAX_YAML_DEPTH} "
                              "levels; refused")
        busy.add(key)
        stack.append((node, depth, True))
        stack.extend((k, depth + 1, False) for k in _children(node) if id(k) not in size)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [x for pair in node.value for x in pair]
    return []


def scenario_from_dict(data: dict[str, Any], origin: str = "<dict>") -> Scenario:
    """Validate a mapping into a :class:`Scenario`.

    Raises
    ------
    ConfigError
        One line per problem, each ``"<origin>: <problem>"`` (all of them, up to
        :data:`MAX_PROBLEMS`).
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{origin}: a scenario is a mapping, not {type(data).__name__}")
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        lines = _problems(exc, data)
        raise ConfigError("\n".join(f"{origin}: {p}" for p in lines)) from None


def _problems(exc: ValidationError, data: dict[str, Any]) -> list[str]:
    """Every problem of a failed validation, one line each: unknown keys with the nearest
    known key ("did you mean ..."), whose missing-key line they then replace; planner keys
    of another version (also when other errors kept the planner's own check from running);
    values shown only when short."""
    errors = exc.errors(include_url=False)
    missing = {tuple(e["loc"]) for e in errors if e["type"] == "missing"}
    explained: set[tuple[Any, ...]] = set()
    lines: list[str] = []
    for err in errors:
        loc = tuple(err["loc"])
        dotted = _dotted(loc)
        if err["type"] == "extra_forbidden":
            prefix, key = loc[:-1], str(loc[-1])
            absent = [str(m[-1]) for m in missing if m[:-1] == prefix]
            known = absent + sorted(_known_keys(prefix) - set(absent))
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = ""
            if close:
                hint = f" (did you mean {close[0]}?)"
                explained.add((*prefix, close[0]))
            lines.append(f"unknown key {dotted!r}{hint}")
            continue
        if err["type"] == "missing":
            continue  # after the unknown keys, which may explain them
        msg = err["msg"].removeprefix("Value error, ").removeprefix("Assertion failed, ")
        for line in msg.splitlines():
            if not dotted or line.startswith(dotted) or f"{dotted}." in line:
                lines.append(line)
            elif err["type"] in ("value_error", "assertion_error") or "input" not in err:
                lines.append(f"{dotted}: {line}")
            else:
                lines.append(f"{dotted}: {line} (got {_short(err['input'])})")
    present = {tuple(e["loc"][:len(m)]) for e in errors for m in missing
               if e["type"] != "missing" and len(e["loc"]) >= len(m)}
    for m in sorted(missing - explained, key=_dotted):
        near = [str(p[-1]) for p in present if p[:-1] == m[:-1] and p != m]
        close = difflib.get_close_matches(str(m[-1]), near, n=1, cutoff=0.6)
        hint = f" (is {close[0]!r} meant to be {str(m[-1])!r}?)" if close else ""
        lines.append(f"missing key {_dotted(m)!r}{hint}")
    planner = data.get("planner")
    if isinstance(planner, dict):
        lines += _foreign_planner_keys(planner.get("version", 1), planner)
    unique = list(dict.fromkeys(lines))
    if len(unique) > MAX_PROBLEMS:
        rest = len(unique) - MAX_PROBLEMS + 1
        unique = unique[:MAX_PROBLEMS - 1] + [f"... and {rest} more problems"]
    return unique


def _dotted(loc: tuple[Any, ...]) -> str:
    """``loc`` as ``a.b.0.c``, parts over 40 characters cut short."""
    parts = (str(p) for p in loc if p != "[key]")
    return ".".join(p if len(p) <= 40 else f"{p[:30]}...({len(p)} characters)" for p in parts)


def _short(value: Any) -> str:
    """``repr(value)``, or a description of it when that is longer than 60 characters."""
    text = repr(value)
    if len(text) <= 60:
        return text
    if isinstance(value, list | tuple | dict):
        return f"a {type(value).__name__} of {len(value)} items"
    return f"{text[:50]}... ({len(text)} characters)"


def _known_keys(loc: tuple[Any, ...]) -> set[str]:
    """The keys the model at ``loc`` accepts (empty when ``loc`` is not a model)."""
    model: Any = Scenario
    for part in loc:
        if isinstance(part, int) or (isinstance(part, str) and part.isdigit()):
            continue  # a list index: same element model
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return set()
        model = _element_model(fields[part].annotation)
    return set(getattr(model, "model_fields", {}))


def _element_model(annotation: Any) -> Any:
    """The pydantic model inside an annotation such as ``list[RobotSpec]`` (or ``None``)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = _element_model(arg)
        if found is not None:
            return found
    return None


def load_scenario(spec: str) -> Scenario:
    """A built-in scenario by name, or a YAML file by path."""
    path = Path(spec)
    if spec.endswith((".yaml", ".yml")) or path.exists():
        if not path.is_file():
            raise ConfigError(f"scenario file {spec!r} does not exist")
        size = path.stat().st_size
        if size > MAX_SCENARIO_BYTES:
            raise ConfigError(f"{path}: the scenario file is {size} bytes, more than the "
                              f"{MAX_SCENARIO_BYTES} accepted")
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte "
                              f"{exc.start})") from None
        return parse_scenario(text, origin=str(path))
    return parse_scenario(builtin_text(spec), origin=spec)
