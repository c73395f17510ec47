"""Scenarios: YAML files validated into typed, frozen configuration.

Every problem of a scenario is found in one pass and reported as a
:class:`~encircle_core.errors.ConfigError` with one line per problem (all of them, up to
:data:`MAX_PROBLEMS`): the field errors (:mod:`encircle_core.sim.scenario_problems`: the
key, its value when short, "did you mean" for an unknown key) and then the cross-field
checks (:mod:`encircle_core.sim.scenario_checks`: planner keys by version, robots, events,
placement), which skip a value a field error already names. Paths name robots by id
(``robots[id=3].pose``). Built-in scenarios are the YAML files in
``encircle_core/sim/scenarios/``.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    create_model,
    model_validator,
)

from encircle_core.control.dfl import TrackerGains
from encircle_core.control.exosystems import PlannerGains
from encircle_core.control.unicycle import RobotParams
from encircle_core.errors import ConfigError
from encircle_core.parameters import Probability, section_fields
from encircle_core.sim.builtin import builtin_names, builtin_text
from encircle_core.sim.scenario_checks import (
    Reader,
    cross_field_problems,
    forcing_named,
    planner_problems,
    target_at,
    target_problems,
)
from encircle_core.sim.scenario_problems import CHECKS_OUTSIDE, checked_outside, field_problems
from encircle_core.sim.scenario_yaml import (
    MAX_SCENARIO_BYTES,
    MAX_YAML_DEPTH,
    MAX_YAML_NODES,
    read_yaml_mapping,
)
from encircle_core.sim.sensing_config import BurstConfig, LocalizationConfig, WorldConfig

__all__ = ["EVENT_SLACK", "GAIN_NAMES", "MAX_PROBLEMS", "MAX_SCENARIO_BYTES", "MAX_YAML_DEPTH",
           "MAX_YAML_NODES", "PARAMETER_NAMES", "Scenario", "builtin_names", "builtin_text",
           "event_record", "load_scenario", "parse_scenario", "pop_due_events",
           "scenario_from_dict"]

#: Gains by their scenario names, and the section that holds each (the names a gains
#: file of ``encircle design`` may hold).
GAIN_NAMES: dict[str, str] = {"K_rho": "planner", "K_phi": "planner", "Omega": "planner",
                              "s": "planner", "K_Omega": "planner", "Kp": "tracker",
                              "Kd": "tracker", "xi_min": "tracker"}
#: What :meth:`Scenario.with_gains` sets: the gains and the planner's radius ``R``.
PARAMETER_NAMES: dict[str, str] = {"R": "planner", **GAIN_NAMES}

Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]

MAX_PROBLEMS = 20
"""Most problems listed for one scenario (the last line says how many more there are)."""
def _raise_problems(lines: list[str]) -> None:
    if lines:
        raise ValueError("\n".join(lines))  # one line per problem (field_problems splits)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    def model_copy(self, *, update: Mapping[str, Any] | None = None,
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
            lines = field_problems(exc, data, type(self))[0]
            raise ConfigError("\n".join(f"{name}: {p}" for p in lines)) from None


class _PlannerSection(_Model):
    """Exosystem of Section 4: the fields of
    :class:`~encircle_core.control.exosystems.PlannerGains` (its annotations are this
    schema) and ``forcing``, Version 3's forcing terms of Eq. (6) by robot id (rad/s;
    ``xi``, the key files already hold, is read as ``forcing``)."""

    forcing: dict[Annotated[int, Field(strict=False)], float] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _older_key(cls, data: Any) -> Any:
        named, lines = forcing_named({"planner": data})
        _raise_problems(lines)
        return named["planner"]

    @model_validator(mode="after")
    def _version_fields(self, info: ValidationInfo) -> _PlannerSection:
        if not checked_outside(info):
            _raise_problems(planner_problems(Reader({"planner": self.model_dump()}, set(),
                                                    Scenario)))
        return self

    @property
    def gains(self) -> PlannerGains:
        """The planner's numbers as the exosystems take them (built once per access from
        validated values)."""
        return PlannerGains(**_dataclass_values(self, PlannerGains))


class _TrackerSection(_Model):
    """DFL gains: the fields of :class:`encircle_core.control.dfl.TrackerGains`."""

    @property
    def gains(self) -> TrackerGains:
        """The tracker's gains as the DFL takes them."""
        return TrackerGains(**_dataclass_values(self, TrackerGains))


class _RobotSection(_Model):
    """Khepera III-class hardware: the fields of
    :class:`encircle_core.control.unicycle.RobotParams`."""

    @property
    def params(self) -> RobotParams:
        """The hardware numbers as the unicycle takes them."""
        return RobotParams(**_dataclass_values(self, RobotParams))


def _dataclass_values(section: BaseModel, cls: type) -> dict[str, Any]:
    return {f.name: getattr(section, f.name) for f in dataclasses.fields(cls)}


def _section(name: str, cls: type, base: type[_Model], **defaults: Any) -> Any:
    """The scenario section ``name``: a model whose fields are the dataclass ``cls``'s
    (annotations, constraints, defaults), so the constraints are stated once."""
    return create_model(name, __base__=base, __module__=__name__, __doc__=base.__doc__,
                        **section_fields(cls, defaults))


PlannerConfig = _section("PlannerConfig", PlannerGains, _PlannerSection, version=1)
TrackerConfig = _section("TrackerConfig", TrackerGains, _TrackerSection)
RobotConfig = _section("RobotConfig", RobotParams, _RobotSection)


class RadioConfig(_Model):
    """Communication set D_c: a disc of ``range`` metres; ``multihop`` relays within a
    connected component. ``loss``: probability that a message is lost (per receiver and
    sender, each control step), optionally in Gilbert-Elliott ``burst``s; ``delay``: its
    latency [s]; ``timeout``: a sender is forgotten when its last message arrived longer
    ago than this [s] (default: 0 without loss, a sender counts in the steps its messages
    arrive; 1 s with loss). See :mod:`encircle_core.sim.phase_radio`."""

    range: Pos = 3.0
    multihop: bool = True
    loss: Probability = 0.0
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
    def _times_increase(self, info: ValidationInfo) -> TargetConfig:
        if not checked_outside(info):
            _raise_problems(target_problems(Reader({"target": self.model_dump()}, set(),
                                                   Scenario)))
        return self


class RobotGains(_Model):
    """Planner gains of one robot that differ from the team's (``planner``): robots that
    run their own ``K_rho``, ``K_phi`` [1/s] or ``Omega`` [rad/s, Version 1, nonzero;
    checked with the scenario]."""

    K_rho: Pos | None = None
    K_phi: Pos | None = None
    Omega: float | None = None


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
    a robot put back elsewhere; only a join takes a pose) or ``kidnap`` (it is removed)."""

    time: NonNeg
    kind: Literal["join", "kidnap"]
    robot: Annotated[int, Field(ge=0)]
    pose: Vec3 | None = None


#: An event is due at a step's time ``k dt`` when ``time <= k dt + EVENT_SLACK`` (the
#: slack absorbs the rounding of ``k dt``; the loop and every process that replays it use it).
EVENT_SLACK = 1e-9


def pop_due_events(pending: list[Event], t: float) -> list[Event]:
    """Remove from ``pending`` (sorted by time) and return the events due at time ``t``."""
    due = []
    while pending and pending[0].time <= t + EVENT_SLACK:
        due.append(pending.pop(0))
    return due


def event_record(event: Event, t: float) -> dict[str, Any]:
    """What ``run.events`` keeps of ``event``, which happened at step time ``t``."""
    return {"time": round(t, 9), "kind": event.kind, "robot": event.robot,
            "scheduled": event.time}


class Scenario(_Model):
    """A whole run (the keys are the README's "Scenario files"). Build one with
    :func:`load_scenario`, :func:`parse_scenario` or :func:`scenario_from_dict`, and
    variants with :meth:`replace` and :meth:`with_gains`; every path validates."""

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
    def _consistent(self, info: ValidationInfo) -> Scenario:
        if not checked_outside(info):
            _raise_problems(cross_field_problems(Reader(self.model_dump(), set(), Scenario)))
        return self

    def __repr__(self) -> str:
        start = sum(r.active for r in self.robots)
        return (f"Scenario({self.name!r}: {len(self.robots)} robots ({start} at t = 0), "
                f"{self.duration:g} s at dt {self.dt:g} s, planner Version "
                f"{self.planner.version} (R {self.planner.R:g} m), {len(self.events)} "
                f"events, seed {self.seed})")

    def __str__(self) -> str:
        return self.__repr__()

    def model_copy(self, *, update: Mapping[str, Any] | None = None,
                   deep: bool = False) -> Scenario:
        """A copy; with ``update`` (top-level keys replaced whole), validated as
        :func:`scenario_from_dict` validates. Raises :class:`ConfigError`."""
        if not update:
            return super().model_copy(deep=deep)
        return scenario_from_dict({**self.model_dump(mode="python"), **update},
                                  origin=self.name)

    def replace(self, **updates: Any) -> Scenario:
        """A new scenario with some keys changed, validated like a loaded one.

        A mapping given for a section (``planner``, ``tracker``, ``robot``, ``radio``,
        ``target``, ``localization``, ``world`` and their subsections) changes only the keys
        it names (a partial, deep-merged update); any other value (a number, a list such as
        ``robots`` or ``events``, the mapping ``planner.forcing``) replaces the old one; ``None``
        resets a key to its default (an optional key is removed).

        Raises
        ------
        ConfigError
            When the result is not a valid scenario (one line per problem).

        Examples
        --------
        >>> import encircle_core as ec
        >>> sc = ec.load_scenario("paper-fig4").replace(planner={"R": 0.7}, duration=60.0)
        >>> sc.planner.R, sc.planner.Omega, sc.duration
        (0.7, 0.06, 60.0)
        """
        if isinstance(updates.get("planner"), Mapping):  # xi, the older key, is forcing
            named, lines = forcing_named({"planner": dict(updates["planner"])})
            if lines:
                raise ConfigError(_problem_lines(lines, self.name))
            updates = {**updates, "planner": named["planner"]}
        return scenario_from_dict(_merged(self, updates), origin=self.name)

    def with_gains(self, **gains: float) -> Scenario:
        """A new validated scenario with planner or tracker parameters replaced.

        Parameters
        ----------
        **gains
            By their scenario names (:data:`PARAMETER_NAMES`): ``R``, ``K_rho``, ``K_phi``,
            ``Omega``, ``s``, ``K_Omega`` (planner, Eqs. (2)-(6)), ``Kp``, ``Kd``, ``xi_min``
            (DFL tracker).

        Raises
        ------
        ConfigError
            One line per unknown name (with the nearest known one) and per value the
            scenario does not accept (a non-positive gain, NaN, a wrong type).

        Examples
        --------
        >>> import encircle_core as ec
        >>> ec.load_scenario("paper-fig4").with_gains(K_phi=0.2, R=0.7).planner.K_phi
        0.2
        """
        lines, sections = [], {}
        for name, value in gains.items():
            section = PARAMETER_NAMES.get(name)
            if section is None:
                close = difflib.get_close_matches(name, PARAMETER_NAMES, n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                lines.append(f"unknown gain {name!r}{hint}; with_gains takes "
                             f"{', '.join(PARAMETER_NAMES)}")
            else:
                sections.setdefault(section, {})[name] = value
        try:
            scenario = self.replace(**sections)
        except ConfigError as exc:
            lines += str(exc).splitlines()
        if lines:
            raise ConfigError("\n".join(lines))
        return scenario

    def robot_gains(self, ids: list[int]) -> PlannerGains:
        """The planner gains with the robots' own (``robots[].planner``) as ``(N,)`` arrays
        in the column order ``ids``; the team's scalars when no robot has its own."""
        g = self.planner.gains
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
        return target_at(self.target.position, self.target.waypoints, t)


def _merged(model: BaseModel, updates: Mapping[str, Any]) -> dict[str, Any]:
    """``model`` as a mapping with ``updates`` applied (see :meth:`Scenario.replace`): a
    mapping for a section merges into it, None removes a key, anything else replaces."""
    data = model.model_dump(mode="python")
    fields = type(model).model_fields
    for key, new in updates.items():
        old = getattr(model, key) if key in fields else None
        if new is None:
            data.pop(key, None)
        elif isinstance(old, BaseModel) and isinstance(new, Mapping):
            data[key] = _merged(old, new)
        else:
            data[key] = new.model_dump(mode="python") if isinstance(new, BaseModel) else new
    return data


def parse_scenario(text: str, origin: str = "<string>") -> Scenario:
    """Validate YAML text into a :class:`Scenario`.

    Texts over :data:`MAX_SCENARIO_BYTES`, documents whose aliases expand to more than
    :data:`MAX_YAML_NODES` nodes ("billion laughs") and documents nested deeper than
    :data:`MAX_YAML_DEPTH` are refused before they are built. An event after the text's
    own ``duration`` is a problem (a file that says its run ends first is wrong).
    """
    return scenario_from_dict(read_yaml_mapping(text, origin), origin,
                              events_within_duration=True)


def scenario_from_dict(data: dict[str, Any], origin: str = "<dict>", *,
                       events_within_duration: bool = False) -> Scenario:
    """Validate a mapping into a :class:`Scenario`, every problem in one pass.

    Parameters
    ----------
    events_within_duration
        Make an event after ``duration`` a problem (:func:`parse_scenario` does: a file's
        events lie in its run). Off by default, so that code may shorten a scenario it
        holds (its later events do not happen; ``run.json`` lists those that did).

    Raises
    ------
    ConfigError
        One line per problem, each ``"<origin>: <problem>"`` (all of them, up to
        :data:`MAX_PROBLEMS`): field errors first, then cross-field problems.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{origin}: a scenario is a mapping, not {type(data).__name__}")
    data, renamed = forcing_named(data)
    if renamed:
        raise ConfigError(_problem_lines(renamed, origin))
    scenario = None
    try:
        scenario = Scenario.model_validate(data, context=CHECKS_OUTSIDE)
        lines, bad = [], set()
    except ValidationError as exc:
        lines, bad = field_problems(exc, data, Scenario)
    lines += cross_field_problems(Reader(data, bad, Scenario),
                                  late_events_ok=not events_within_duration)
    if lines or scenario is None:
        raise ConfigError(_problem_lines(lines or ["not a valid scenario"], origin))
    return scenario


def _problem_lines(lines: list[str], origin: str) -> str:
    """The message of a :class:`ConfigError`: each distinct line once, prefixed by
    ``origin``, at most :data:`MAX_PROBLEMS` lines."""
    unique = list(dict.fromkeys(lines))
    if len(unique) > MAX_PROBLEMS:
        rest = len(unique) - MAX_PROBLEMS + 1
        unique = unique[:MAX_PROBLEMS - 1] + [f"... and {rest} more problems"]
    return "\n".join(f"{origin}: {p}" for p in unique)


def load_scenario(spec: str | os.PathLike[str]) -> Scenario:
    """A built-in scenario by name, or a YAML file by path.

    Raises
    ------
    ConfigError
        For an unknown name (with the nearest built-in one), a missing, oversized or
        non-UTF-8 file, or an invalid scenario (one line per problem).
    """
    if not isinstance(spec, str | os.PathLike):
        raise ConfigError(f"a scenario is a built-in name or a YAML path, not "
                          f"{type(spec).__name__}")
    path = Path(spec)
    spec = str(spec)
    if spec.endswith((".yaml", ".yml")) or path.exists():
        if not path.is_file():
            close = difflib.get_close_matches(path.stem, builtin_names(), n=1)
            hint = f" (did you mean the built-in {close[0]!r}?)" if close and \
                path.parent == Path() else ""
            raise ConfigError(f"scenario file {spec!r} does not exist{hint}")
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
