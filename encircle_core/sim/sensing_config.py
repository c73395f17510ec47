"""The scenario's sensing sections: ``localization`` (laser, detector, odometry, filter, and
a silent target's identification and phase frames) and
``world`` (extra bodies in the scans), and ``radio``'s loss and delay.

These pydantic models are the schema (validated like the rest of the scenario, one-line
errors); :func:`agent_params` is the one mapping onto the dataclass parameters of the
sensing and localization code (:class:`~encircle_core.sim.agent.AgentParams`). A key left
out keeps the dataclass default, so the defaults live in one place (the dataclasses).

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

from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

if TYPE_CHECKING:
    from encircle_core.sim.agent import AgentParams

__all__ = ["LaserConfig", "DetectorConfig", "OdometryConfig", "RegistrationConfig",
           "FilterConfig", "IdentificationConfig", "FramesConfig", "LocalizationConfig",
           "ClutterSpec", "FalseFeatureSpec", "WorldConfig", "BurstConfig", "agent_params"]

Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]
Prob = Annotated[float, Field(ge=0, lt=1)]
OpenProb = Annotated[float, Field(gt=0, lt=1)]
Angle = Annotated[float, Field(gt=0, le=3.141592653589793 / 2)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Count = Annotated[int, Field(ge=1)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    def given(self) -> dict[str, Any]:
        """The keys the scenario sets (the rest keep the dataclass defaults)."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


class LaserConfig(_Model):
    """:class:`~encircle_core.sensing.LaserParams`; ``period`` [s] = 1 / rate."""

    n_beams: Annotated[int, Field(ge=2)] | None = None
    fov: Annotated[float, Field(gt=0, le=6.283185307179586)] | None = None
    period: Pos | None = None
    min_range: NonNeg | None = None
    max_range: Pos | None = None
    range_sigma: NonNeg | None = None
    range_sigma_rel: NonNeg | None = None
    dropout_prob: Prob | None = None

    @model_validator(mode="after")
    def _ranges(self) -> LaserConfig:
        lo, hi = self.min_range, self.max_range
        if lo is not None and hi is not None and lo >= hi:
            raise ValueError(f"localization.laser.min_range ({lo}) must be below max_range "
                             f"({hi})")
        return self


class DetectorConfig(_Model):
    """:class:`~encircle_core.sensing.DetectorParams` (m, rad)."""

    jump: Pos | None = None
    breakpoint_angle: Annotated[float, Field(gt=0, lt=3.141592653589793 / 2)] | None = None
    min_width: NonNeg | None = None
    max_width: Pos | None = None
    width_tolerance: NonNeg | None = None
    min_points: Annotated[int, Field(ge=1)] | None = None
    max_incidence: Angle | None = None
    cov_floor: NonNeg | None = None

    @model_validator(mode="after")
    def _widths(self) -> DetectorConfig:
        lo, hi = self.min_width, self.max_width
        if lo is not None and hi is not None and lo > hi:
            raise ValueError(f"localization.detector.min_width ({lo}) exceeds max_width "
                             f"({hi})")
        return self


class OdometryConfig(_Model):
    """Odometry actually applied: noise std ``rel_xy * d`` (x, y) and ``rel_theta *
    |dtheta| + theta_per_m * d`` (heading), d the distance travelled; ``bias`` a fractional
    scale error (see the module notes)."""

    rel_xy: NonNeg | None = None
    rel_theta: NonNeg | None = None
    theta_per_m: NonNeg | None = None
    bias: Annotated[float, Field(gt=-1, lt=1)] | None = None


class RegistrationConfig(_Model):
    """:class:`~encircle_core.localization.RegistrationParams` (the marker offset is the
    marker's)."""

    pair_gate: Pos | None = None
    gate: Pos | None = None
    min_score: Annotated[int, Field(ge=0)] | None = None
    score_slack: Annotated[int, Field(ge=0)] | None = None
    merge_distance: Pos | None = None
    merge_angle: Pos | None = None


class FilterConfig(_Model):
    """The multi-EKF (:class:`~encircle_core.localization.MultiEKFParams`: its odometry
    model is what the filter assumes; the occlusion model of its visibility prediction),
    the registration, how often registrations are spawned into a running bank, and the
    implementation (``backend``: ``compiled``, batched over every filter of a scan in one
    numba call, or ``reference``, the plain numpy filters one by one)."""

    gate: Pos | None = None
    p_detect: OpenProb | None = None
    clutter_density: Pos | None = None
    prune_weight: Prob | None = None
    merge_distance: Pos | None = None
    merge_angle: Pos | None = None
    odo_floor_xy: NonNeg | None = None
    odo_rel_xy: NonNeg | None = None
    odo_floor_theta: NonNeg | None = None
    odo_rel_theta: NonNeg | None = None
    odo_theta_per_m: NonNeg | None = None
    occlusion: bool | None = None
    other_sigma: Pos | None = None
    marker_half_width: Pos | None = None
    occluder_radius: Pos | None = None
    occlusion_depth: Pos | None = None
    occlusion_pad: NonNeg | None = None
    registration: RegistrationConfig = Field(default_factory=RegistrationConfig)
    spawn_weight: Prob | None = None
    respawn_every: Annotated[int, Field(ge=0)] | None = None
    track_robots: bool | None = None
    backend: Literal["compiled", "reference"] | None = None


class IdentificationConfig(_Model):
    """A silent target's identification
    (:class:`~encircle_core.localization.target.TargetParams`: lengths in m, counts in
    scans; its module notes say what each does)."""

    explain_radius: Pos | None = None
    gate: Pos | None = None
    q: Pos | None = None
    q_rel_xy: Pos | None = None
    q_rel_theta: Pos | None = None
    q_theta_per_m: Pos | None = None
    r: Pos | None = None
    r_teammate: Pos | None = None
    min_hits: Count | None = None
    min_support: Count | None = None
    support_scans: Count | None = None
    forget_scans: Count | None = None
    keep_locked_scans: Count | None = None
    still_slack: Pos | None = None
    max_drift: Pos | None = None
    confirm_travel: NonNeg | None = None
    chi2_gate: Pos | None = None
    outlier_views: Count | None = None
    views_gain: Annotated[float, Field(gt=0, le=1)] | None = None


class FramesConfig(_Model):
    """The phase frames locked about a silent target
    (:class:`~encircle_core.localization.phase_frames.FrameParams`: ``tol`` [m], ``agree``
    [rad], ``lock_scans`` [scans], ``dominance`` a filter weight)."""

    tol: Pos | None = None
    agree: Pos | None = None
    lock_scans: Count | None = None
    dominance: Annotated[float, Field(ge=0, le=1)] | None = None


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

    p_good_to_bad: Prob
    p_bad_to_good: OpenProb
    loss_bad: Annotated[float, Field(ge=0, le=1)]


def agent_params(cfg: LocalizationConfig | None) -> AgentParams:
    """The one mapping of the ``localization`` section onto
    :class:`~encircle_core.sim.agent.AgentParams` (keys left out keep the defaults)."""
    from dataclasses import replace

    from encircle_core.sim.agent import AgentParams

    base = AgentParams()
    if cfg is None:
        return base
    laser = cfg.laser.given()
    if "period" in laser:
        laser["rate_hz"] = 1.0 / laser.pop("period")
    f = cfg.filter.given()
    f.pop("registration")
    own = {k: f.pop(k) for k in ("spawn_weight", "respawn_every", "track_robots", "backend")
           if k in f}
    odo = {f"odo_{k}": v for k, v in cfg.odometry.given().items()}
    return replace(base, laser=replace(base.laser, **laser),
                   detector=replace(base.detector, **cfg.detector.given()),
                   registration=replace(base.registration, **cfg.filter.registration.given()),
                   ekf=replace(base.ekf, **f),
                   target=replace(base.target, **cfg.identification.given()),
                   frames=replace(base.frames, **cfg.frames.given()), **odo, **own)
