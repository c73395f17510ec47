"""The scenario's sensing sections: ``localization`` (laser, detector, odometry, filter, a
silent target's identification and phase frames, and localization through teammates) and
``world`` (extra bodies in the scans), and ``radio``'s loss and delay.

These pydantic models are the schema (validated like the rest of the scenario, one-line
errors). The ``localization`` sections are generated from the fields of the dataclasses
the sensing and localization code takes (:func:`~encircle_core.parameters.section_fields`),
so a key and its field read one statement of their domain, and a section's rule across
fields is the dataclass's own (:data:`SECTION_RULES`); :func:`agent_params` is the one
mapping onto those dataclasses (:class:`~encircle_core.sim.agent.AgentParams`). A key left
out (None) keeps the dataclass default, so the defaults live in one place (the
dataclasses; docs/architecture.md, "Configuration: one layer").

Choices
-------
* ``laser.period`` [s] is the scan period (``rate_hz = 1 / period``); scans happen every
  ``round(period / dt)`` control steps.
* ``odometry.bias`` is a fractional scale error of the odometry (a wrong wheel radius):
  the reading of an increment ``u`` is ``(1 + bias) u`` plus the noise; the filters do not
  know it.
* ``world.clutter``: robot-sized bodies. ``marker: false`` is a square body of the robot's
  ``body_diameter`` in the scan plane (no marker: a box, a chair leg); ``marker: true`` is
  a silent marker carrier (a robot that fell silent: it carries a marker but neither scans
  nor talks). ``world.false_features``: marker-sized square posts, which the detector
  cannot tell from markers.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, create_model, model_validator

from encircle_core.localization.chaining import ChainParams
from encircle_core.localization.multi_ekf import MultiEKFParams
from encircle_core.localization.phase_frames import FrameParams
from encircle_core.localization.registration import RegistrationParams
from encircle_core.localization.target import TargetParams
from encircle_core.parameters import OpenProbability, Probability, UnitInterval, section_fields
from encircle_core.sensing.detector import DetectorParams, detector_problems
from encircle_core.sensing.laser import LaserParams, laser_problems
from encircle_core.sim.agent import AgentParams
from encircle_core.sim.scenario_problems import checked_outside
from encircle_core.sim.search import SearchParams

__all__ = ["LaserConfig", "DetectorConfig", "OdometryConfig", "RegistrationConfig",
           "FilterConfig", "IdentificationConfig", "FramesConfig", "ChainingConfig",
           "SearchConfig",
           "LocalizationConfig",
           "ClutterSpec", "FalseFeatureSpec", "WorldConfig", "BurstConfig", "SECTION_RULES",
           "agent_params", "section_rule_problems"]

Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    def given(self) -> dict[str, Any]:
        """The keys the scenario sets (the rest keep the dataclass defaults)."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


def _keys(cls: type, leave_out: tuple[str, ...] = (), **renamed: str) -> dict[str, str]:
    """``{key: field}`` of the dataclass ``cls`` in its order, without ``leave_out`` (the
    parameters a scenario does not set) and with ``renamed`` keys (``key=field``)."""
    key_of = {field: key for key, field in renamed.items()}
    return {key_of.get(f.name, f.name): f.name for f in dataclasses.fields(cls)
            if f.init and f.name not in leave_out}


def _section(name: str, doc: str, *parts: tuple[type, dict[str, str]],
             rule: str | None = None, **extra: Any) -> Any:
    """A sensing section whose optional keys are the dataclasses' fields (``parts``: each
    dataclass with its ``{key: field}``), plus ``extra`` fields; ``doc`` is its docstring
    (the schema page's description). With ``rule`` (a key of :data:`SECTION_RULES`), the
    section's rule across fields runs when the section is validated by itself (inside a
    scenario, the scenario's cross-field pass runs it beside the field errors)."""
    fields: dict[str, Any] = {}
    for cls, keys in parts:
        fields.update(section_fields(cls, keys=keys, optional=True))
    validators = {}
    if rule is not None:
        def check(self: BaseModel, info: ValidationInfo) -> BaseModel:
            if not checked_outside(info):
                lines = section_rule_problems(rule, self.model_dump())
                if lines:
                    raise ValueError("\n".join(lines))  # one line per problem
            return self

        validators["_rule"] = model_validator(mode="after")(check)
    return create_model(name, __base__=_Model, __module__=__name__, __doc__=doc,
                        __validators__=validators, **fields, **extra)


@functools.cache
def _defaults() -> AgentParams:
    return AgentParams()


#: The sections' rules across fields: ``{section: (keys read, rule, AgentParams
#: attribute with the defaults)}``; each rule is the dataclass's own, so the scenario and
#: the dataclass refuse the same values.
SECTION_RULES: dict[str, tuple[tuple[str, ...], Callable[[Mapping[str, Any], str], list[str]],
                               str]] = {
    "laser": (("min_range", "max_range"), laser_problems, "laser"),
    "detector": (("min_width", "max_width"), detector_problems, "detector"),
}


def section_rule_problems(section: str, given: Mapping[str, Any]) -> list[str]:
    """The rule of ``localization.<section>`` (:data:`SECTION_RULES`) on the keys ``given``
    (None or left out: the default the run takes), one line per problem."""
    keys, rule, attribute = SECTION_RULES[section]
    default = getattr(_defaults(), attribute)
    values = {k: getattr(default, k) if given.get(k) is None else given[k] for k in keys}
    return rule(values, f"localization.{section}")


#: The section keys that are not their field's name: ``period`` [s] takes ``rate_hz``'s
#: domain (a positive period is a positive rate; :func:`agent_params` inverts it), the
#: odometry's keys are the agent's ``odo_*`` fields.
_LASER_KEYS = _keys(LaserParams, period="rate_hz")
_ODOMETRY_KEYS = {key: f"odo_{key}" for key in ("rel_xy", "rel_theta", "theta_per_m", "bias")}
#: The filter keys that are the agent's own (the rest are the multi-EKF's).
_AGENT_FILTER_KEYS = ("spawn_weight", "respawn_every", "track_robots", "backend")

LaserConfig = _section(
    "LaserConfig",
    """:class:`~encircle_core.sensing.LaserParams`; ``period`` [s] = 1 / rate.""",
    (LaserParams, _LASER_KEYS), rule="laser")
DetectorConfig = _section(
    "DetectorConfig",
    """:class:`~encircle_core.sensing.DetectorParams` (m, rad).""",
    (DetectorParams, _keys(DetectorParams, ("marker_thickness",))), rule="detector")
OdometryConfig = _section(
    "OdometryConfig",
    """Odometry actually applied: noise std ``rel_xy * d`` (x, y) and ``rel_theta *
    |dtheta| + theta_per_m * d`` (heading), d the distance travelled; ``bias`` a fractional
    scale error (see the module notes).""",
    (AgentParams, _ODOMETRY_KEYS))
RegistrationConfig = _section(
    "RegistrationConfig",
    """:class:`~encircle_core.localization.RegistrationParams` (the marker offset is the
    marker's).""",
    (RegistrationParams, _keys(RegistrationParams, ("offset", "cov_floor"))))
FilterConfig = _section(
    "FilterConfig",
    """The multi-EKF (:class:`~encircle_core.localization.MultiEKFParams`: its odometry
    model is what the filter assumes; the occlusion model of its visibility prediction),
    the registration, how often registrations are spawned into a running bank, and the
    implementation (``backend``: ``compiled``, batched over every filter of a scan in one
    numba call, or ``reference``, the plain numpy filters one by one).""",
    (MultiEKFParams, _keys(MultiEKFParams, ("offset", "perception", "max_incidence",
                                            "marker_yaw"))),
    registration=(RegistrationConfig, Field(default_factory=RegistrationConfig)),
    **section_fields(AgentParams, keys={k: k for k in _AGENT_FILTER_KEYS}, optional=True))
IdentificationConfig = _section(
    "IdentificationConfig",
    """A silent target's identification
    (:class:`~encircle_core.localization.target.TargetParams`: lengths in m, counts in
    scans; its module notes say what each does).""",
    (TargetParams, _keys(TargetParams)))
FramesConfig = _section(
    "FramesConfig",
    """The phase frames locked about a silent target
    (:class:`~encircle_core.localization.phase_frames.FrameParams`: ``tol`` [m], ``agree``
    [rad], ``lock_scans`` [scans], ``dominance`` a filter weight).""",
    (FrameParams, _keys(FrameParams)))
ChainingConfig = _section(
    "ChainingConfig",
    """Localization through teammates with a cooperating target
    (:class:`~encircle_core.localization.chaining.ChainParams`: ``max_hops`` the most
    teammates an estimate may come through, 0 off; ``dominance`` the weight the filter
    on the teammate must give its dominant hypothesis; ``confirm_travel`` [m] the motion
    that filter must have seen).""",
    (ChainParams, _keys(ChainParams)))
SearchConfig = _section(
    "SearchConfig",
    """What a robot without a belief does
    (:class:`~encircle_core.sim.search.SearchParams`: after ``after`` [s] without one it
    turns in place at ``turn_rate`` [rad/s]; 0 keeps it still).""",
    (SearchParams, _keys(SearchParams)))


class LocalizationConfig(_Model):
    """How each robot knows its pose about the target, and the on-board sensing stack of
    the laser loop (every key optional). ``mode``: ``laser`` (the default; the sections
    below) or ``ideal`` (the true pose); ``simulate(localization=)`` and ``encircle
    simulate --localization`` override it."""

    mode: Literal["laser", "ideal"] = "laser"
    laser: LaserConfig = Field(default_factory=LaserConfig)
    detector: DetectorConfig = Field(default_factory=DetectorConfig)
    odometry: OdometryConfig = Field(default_factory=OdometryConfig)
    filter: FilterConfig = Field(default_factory=FilterConfig)
    identification: IdentificationConfig = Field(default_factory=IdentificationConfig)
    frames: FramesConfig = Field(default_factory=FramesConfig)
    chaining: ChainingConfig = Field(default_factory=ChainingConfig)
    search: SearchConfig = Field(default_factory=SearchConfig)


class ClutterSpec(_Model):
    """A robot-sized body at ``position`` [m] with ``heading`` [rad]; ``marker``: it
    carries a marker (a silent robot) or not (a plain body)."""

    position: Vec2
    heading: float = 0.0
    marker: bool = False


class FalseFeatureSpec(_Model):
    """A marker-sized square post at ``position`` [m] (``yaw`` [rad])."""

    position: Vec2
    yaw: float = 0.0


class WorldConfig(_Model):
    """Extra bodies the lasers see (they neither move nor talk)."""

    clutter: list[ClutterSpec] = Field(default_factory=list)
    false_features: list[FalseFeatureSpec] = Field(default_factory=list)


class BurstConfig(_Model):
    """Gilbert-Elliott burst loss per (receiver, sender) link: a good and a bad state,
    switching with ``p_good_to_bad`` and ``p_bad_to_good`` per control step; a message is
    lost with ``radio.loss`` in the good state and ``loss_bad`` in the bad one."""

    p_good_to_bad: Probability
    p_bad_to_good: OpenProbability
    loss_bad: UnitInterval


def agent_params(cfg: LocalizationConfig | None) -> AgentParams:
    """The one mapping of the ``localization`` section onto
    :class:`~encircle_core.sim.agent.AgentParams` (keys left out keep the defaults)."""
    from dataclasses import replace

    base = _defaults()
    if cfg is None:
        return base
    laser = cfg.laser.given()
    if "period" in laser:
        laser["rate_hz"] = 1.0 / laser.pop("period")
    f = cfg.filter.given()
    f.pop("registration")
    own = {k: f.pop(k) for k in _AGENT_FILTER_KEYS if k in f}
    odo = {_ODOMETRY_KEYS[k]: v for k, v in cfg.odometry.given().items()}
    return replace(base, laser=replace(base.laser, **laser),
                   detector=replace(base.detector, **cfg.detector.given()),
                   registration=replace(base.registration, **cfg.filter.registration.given()),
                   ekf=replace(base.ekf, **f),
                   target=replace(base.target, **cfg.identification.given()),
                   frames=replace(base.frames, **cfg.frames.given()),
                   chaining=replace(base.chaining, **cfg.chaining.given()),
                   search=replace(base.search, **cfg.search.given()), **odo, **own)
