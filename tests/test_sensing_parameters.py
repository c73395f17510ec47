"""One parameter layer for the sensing and filter dataclasses: the scenario's
``localization`` sections are generated from their fields, so a value is refused by the
YAML and by the dataclass alike (a table written by hand, so that a constraint dropped
on either side fails it), each class reports every bad field at once, and no check runs
per step of a run."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from pydantic import ValidationError

import encircle_core as ec
from encircle_core.localization.multi_ekf import MultiEKFParams
from encircle_core.localization.phase_frames import FrameParams
from encircle_core.localization.registration import RegistrationParams
from encircle_core.localization.target import TargetParams
from encircle_core.sensing.detector import DetectorParams
from encircle_core.sensing.laser import LaserParams
from encircle_core.sensing.perception import PerceptionSet
from encircle_core.sensing.radio import ChannelParams, RadioParams
from encircle_core.sensing.scene import MarkerParams
from encircle_core.sim import sensing_config
from encircle_core.sim.agent import AgentParams

TINY = 1e-9
HALF_PI = math.pi / 2
POSITIVE = ([0.0, -1.0], [TINY])
NON_NEGATIVE = ([-TINY], [0.0])
COUNT = ([0, 1.0], [1])
NON_NEGATIVE_INTEGER = ([-1, 0.5], [0])
PROBABILITY = ([1.0, -TINY], [0.0, 1 - TINY])
OPEN_PROBABILITY = ([0.0, 1.0], [TINY, 1 - TINY])
UNIT = ([-TINY, 1 + TINY], [0.0, 1.0])
BOOLEAN = ([1, "true"], [False, True])

# (section of localization, key, the dataclass's attribute of AgentParams or "agent",
#  field, (refused, accepted)); written out, not derived from the annotations.
TABLE = [
    ("laser", "n_beams", "laser", "n_beams", ([1, 2.0], [2])),
    ("laser", "fov", "laser", "fov", ([0.0, 2 * math.pi], [TINY, 2 * math.pi - TINY])),
    ("laser", "period", "laser", "rate_hz", POSITIVE),
    ("laser", "min_range", "laser", "min_range", NON_NEGATIVE),
    ("laser", "max_range", "laser", "max_range", ([0.0], [0.02 + TINY])),
    ("laser", "range_sigma", "laser", "range_sigma", NON_NEGATIVE),
    ("laser", "range_sigma_rel", "laser", "range_sigma_rel", NON_NEGATIVE),
    ("laser", "dropout_prob", "laser", "dropout_prob", PROBABILITY),
    ("detector", "jump", "detector", "jump", POSITIVE),
    ("detector", "breakpoint_angle", "detector", "breakpoint_angle",
     ([0.0, HALF_PI], [TINY, HALF_PI - TINY])),
    ("detector", "min_width", "detector", "min_width", NON_NEGATIVE),
    ("detector", "max_width", "detector", "max_width", ([0.0], [0.01])),
    ("detector", "width_tolerance", "detector", "width_tolerance", NON_NEGATIVE),
    ("detector", "min_points", "detector", "min_points", COUNT),
    ("detector", "max_incidence", "detector", "max_incidence", ([0.0, HALF_PI + TINY],
                                                                [TINY, HALF_PI])),
    ("detector", "cov_floor", "detector", "cov_floor", NON_NEGATIVE),
    ("odometry", "rel_xy", "agent", "odo_rel_xy", NON_NEGATIVE),
    ("odometry", "rel_theta", "agent", "odo_rel_theta", NON_NEGATIVE),
    ("odometry", "theta_per_m", "agent", "odo_theta_per_m", NON_NEGATIVE),
    ("odometry", "bias", "agent", "odo_bias", ([-1.0, 1.0], [-1 + TINY, 1 - TINY])),
    ("filter", "gate", "ekf", "gate", POSITIVE),
    ("filter", "p_detect", "ekf", "p_detect", OPEN_PROBABILITY),
    ("filter", "clutter_density", "ekf", "clutter_density", POSITIVE),
    ("filter", "prune_weight", "ekf", "prune_weight", PROBABILITY),
    ("filter", "merge_distance", "ekf", "merge_distance", POSITIVE),
    ("filter", "merge_angle", "ekf", "merge_angle", POSITIVE),
    ("filter", "odo_floor_xy", "ekf", "odo_floor_xy", NON_NEGATIVE),
    ("filter", "odo_rel_xy", "ekf", "odo_rel_xy", NON_NEGATIVE),
    ("filter", "odo_floor_theta", "ekf", "odo_floor_theta", NON_NEGATIVE),
    ("filter", "odo_rel_theta", "ekf", "odo_rel_theta", NON_NEGATIVE),
    ("filter", "odo_theta_per_m", "ekf", "odo_theta_per_m", NON_NEGATIVE),
    ("filter", "occlusion", "ekf", "occlusion", BOOLEAN),
    ("filter", "other_sigma", "ekf", "other_sigma", NON_NEGATIVE),
    ("filter", "marker_half_width", "ekf", "marker_half_width", POSITIVE),
    ("filter", "occluder_radius", "ekf", "occluder_radius", POSITIVE),
    ("filter", "occlusion_depth", "ekf", "occlusion_depth", NON_NEGATIVE),
    ("filter", "occlusion_pad", "ekf", "occlusion_pad", NON_NEGATIVE),
    ("filter", "spawn_weight", "agent", "spawn_weight", PROBABILITY),
    ("filter", "respawn_every", "agent", "respawn_every", NON_NEGATIVE_INTEGER),
    ("filter", "track_robots", "agent", "track_robots", BOOLEAN),
    ("filter", "backend", "agent", "backend", (["fast", 1], ["reference", "compiled"])),
    ("filter.registration", "pair_gate", "registration", "pair_gate", POSITIVE),
    ("filter.registration", "gate", "registration", "gate", POSITIVE),
    ("filter.registration", "min_score", "registration", "min_score",
     NON_NEGATIVE_INTEGER),
    ("filter.registration", "score_slack", "registration", "score_slack",
     NON_NEGATIVE_INTEGER),
    ("filter.registration", "merge_distance", "registration", "merge_distance", POSITIVE),
    ("filter.registration", "merge_angle", "registration", "merge_angle", POSITIVE),
    *[("identification", key, "target", key, POSITIVE)
      for key in ("explain_radius", "gate", "q", "q_rel_xy", "q_rel_theta", "q_theta_per_m",
                  "r", "r_teammate", "still_slack", "max_drift", "chi2_gate")],
    *[("identification", key, "target", key, COUNT)
      for key in ("min_hits", "min_support", "support_scans", "forget_scans",
                  "keep_locked_scans", "outlier_views")],
    ("identification", "confirm_travel", "target", "confirm_travel", NON_NEGATIVE),
    ("identification", "views_gain", "target", "views_gain", ([0.0, 1 + TINY], [TINY, 1.0])),
    ("frames", "tol", "frames", "tol", POSITIVE),
    ("frames", "agree", "frames", "agree", POSITIVE),
    ("frames", "lock_scans", "frames", "lock_scans", COUNT),
    ("frames", "dominance", "frames", "dominance", UNIT),
    ("chaining", "max_hops", "chaining", "max_hops", NON_NEGATIVE_INTEGER),
    ("chaining", "dominance", "chaining", "dominance", UNIT),
    ("chaining", "confirm_travel", "chaining", "confirm_travel", NON_NEGATIVE),
    ("search", "after", "search", "after", POSITIVE),
    ("search", "turn_rate", "search", "turn_rate", NON_NEGATIVE),
]
# Refused by every number field (the models refuse NaN, infinities, strings and bools).
NOT_NUMBERS = [math.nan, math.inf, "0.5", True]
BASE = ec.load_scenario("paper-fig4").model_dump(mode="python")


def _in_yaml(section: str, key: str, value: object) -> str | None:
    """The scenario's refusal of ``localization.<section>.<key>: value`` (None: valid)."""
    node: dict = {key: value}
    for part in reversed(section.split(".")):
        node = {part: node}
    try:
        ec.scenario_from_dict({**BASE, "localization": node})
    except ec.ConfigError as exc:
        return str(exc)
    return None


def _in_python(owner: str, field: str, key: str, value: object) -> str | None:
    """The dataclass's refusal of ``field=value`` (None: valid); ``period`` is 1 / rate."""
    base = AgentParams() if owner == "agent" else getattr(AgentParams(), owner)
    if key == "period" and isinstance(value, float) and value != 0 and math.isfinite(value):
        value = 1.0 / value
    try:
        dataclasses.replace(base, **{field: value})
    except ec.ConfigError as exc:
        return str(exc)
    return None


@pytest.mark.parametrize(("section", "key", "owner", "field", "values"), TABLE,
                         ids=[f"{row[0]}.{row[1]}" for row in TABLE])
def test_the_scenario_and_the_dataclass_refuse_the_same_values(section, key, owner, field,
                                                               values) -> None:
    refused, accepted = values
    numeric = isinstance(accepted[0], int | float) and not isinstance(accepted[0], bool)
    for value in refused + (NOT_NUMBERS if numeric else []):
        yaml_error, python_error = _in_yaml(section, key, value), _in_python(owner, field,
                                                                             key, value)
        assert yaml_error is not None and f"localization.{section}.{key}" in yaml_error, \
            (key, value, yaml_error)
        assert python_error is not None and f".{field}: " in python_error, \
            (field, value, python_error)
        assert "\n" not in yaml_error and "\n" not in python_error
    for value in accepted:
        assert _in_yaml(section, key, value) is None, (key, value)
        assert _in_python(owner, field, key, value) is None, (field, value)


def test_the_table_holds_every_key_of_every_sensing_section() -> None:
    sections = {"laser": sensing_config.LaserConfig, "detector": sensing_config.DetectorConfig,
                "odometry": sensing_config.OdometryConfig,
                "filter": sensing_config.FilterConfig,
                "filter.registration": sensing_config.RegistrationConfig,
                "identification": sensing_config.IdentificationConfig,
                "frames": sensing_config.FramesConfig,
                "chaining": sensing_config.ChainingConfig,
                "search": sensing_config.SearchConfig}
    keys = {(s, k) for s, model in sections.items() for k in model.model_fields
            if (s, k) != ("filter", "registration")}
    assert keys == {(row[0], row[1]) for row in TABLE}


def test_the_sections_keep_their_dataclass_defaults_as_none() -> None:
    """Every sensing key is optional (None: the dataclass default), as before, so the
    schema page, the scenario files and run.json stay the same."""
    for model in (sensing_config.LaserConfig, sensing_config.FilterConfig,
                  sensing_config.IdentificationConfig):
        for name, field in model.model_fields.items():
            if name != "registration":
                assert field.default is None, name
    assert sensing_config.agent_params(ec.load_scenario("paper-fig4").localization) \
        == AgentParams()


@pytest.mark.parametrize(("section", "given", "needle"), [
    ("laser", {"min_range": 2.0}, "localization.laser.min_range (2.0) must be below "
                                  "max_range (2.0)"),
    ("laser", {"min_range": 0.5, "max_range": 0.3}, "min_range (0.5) must be below"),
    ("detector", {"min_width": 0.2}, "localization.detector.min_width (0.2) exceeds "
                                     "max_width (0.12)"),
])
def test_the_rules_across_fields_are_the_dataclasses_own(section, given, needle) -> None:
    """A key left out takes the default the run takes (``min_range: 2.0`` alone is the
    default ``max_range``), and the dataclass refuses the same values with the same rule."""
    err = _in_yaml(section, next(iter(given)), given[next(iter(given))]) if len(given) == 1 \
        else None
    if err is None:
        with pytest.raises(ec.ConfigError) as info:
            ec.scenario_from_dict({**BASE, "localization": {section: given}})
        err = str(info.value)
    assert needle in err
    with pytest.raises(ec.ConfigError, match="must be below|exceeds"):
        dataclasses.replace(getattr(AgentParams(), section), **given)


def test_a_section_rule_and_a_field_error_are_reported_at_once() -> None:
    with pytest.raises(ec.ConfigError) as info:
        ec.scenario_from_dict({**BASE, "localization": {
            "laser": {"min_range": 0.5, "max_range": 0.3, "dropout_prob": 1.5},
            "detector": {"min_width": 0.2, "jump": 0.0}}})
    lines = str(info.value).splitlines()
    for needle in ("laser.dropout_prob", "laser.min_range (0.5)", "detector.jump",
                   "detector.min_width (0.2)"):
        assert sum(needle in line for line in lines) == 1, (needle, lines)
    with pytest.raises(ValidationError, match="min_range"):  # the section by itself
        sensing_config.LaserConfig.model_validate({"min_range": 3.0})


@pytest.mark.parametrize(("make", "fields"), [
    (lambda: LaserParams(n_beams=1, dropout_prob=1.0), ("n_beams", "dropout_prob")),
    (lambda: LaserParams(min_range=0.5, max_range=0.3, fov=7.0), ("fov", "min_range")),
    (lambda: DetectorParams(jump=0.0, marker_thickness=-1.0), ("jump", "marker_thickness")),
    (lambda: MarkerParams(width=0.0, offset=math.nan), ("width", "offset")),
    (lambda: PerceptionSet(radius=-1.0, blind_sectors=((0.3, 0.1),)),
     ("radius", "blind_sectors")),
    (lambda: PerceptionSet(half_angle=4.0, min_range=3.0), ("half_angle", "min_range")),
    (lambda: RadioParams(comm_range=0.0, hold_steps=0), ("comm_range", "hold_steps")),
    (lambda: ChannelParams(loss=1.0, burst=(0.1, 0.0, 0.5)), ("loss", "burst")),
    (lambda: RegistrationParams(offset=math.inf, cov_floor=(1e-3, -1.0, 1e-3)),
     ("offset", "cov_floor")),
    (lambda: TargetParams(gate=0.0, min_hits=0), ("gate", "min_hits")),
    (lambda: FrameParams(tol=-1.0, dominance=1.5), ("tol", "dominance")),
    (lambda: MultiEKFParams(perception=2.0, max_incidence=2.0), ("perception",
                                                                 "max_incidence")),
    (lambda: MultiEKFParams(marker_yaw=math.nan, p_detect=1.0), ("p_detect", "marker_yaw")),
    (lambda: AgentParams(backend="fast", odo_bias=1.0), ("odo_bias", "backend")),
])
def test_a_class_built_in_python_reports_two_bad_fields_in_one_error(make, fields) -> None:
    with pytest.raises(ec.ConfigError) as info:
        make()
    lines = str(info.value).splitlines()
    assert len(lines) == 2, lines
    for field in fields:
        assert sum(f".{field}" in line for line in lines) == 1, (field, lines)
    assert all("(got " in line or "must be below" in line or "not an interval" in line
               for line in lines)


def test_integer_fields_take_numpy_integers_and_refuse_bools() -> None:
    assert LaserParams(n_beams=np.int64(100)).n_beams == 100
    assert TargetParams(min_hits=np.int32(3)).min_hits == 3
    for bad in (True, 3.0):
        with pytest.raises(ec.ConfigError, match="LaserParams.n_beams"):
            LaserParams(n_beams=bad)


@pytest.mark.parametrize(("key", "index", "values"), [
    ("p_good_to_bad", 0, PROBABILITY), ("p_bad_to_good", 1, OPEN_PROBABILITY),
    ("loss_bad", 2, UNIT)])
def test_the_radio_burst_and_the_channel_refuse_the_same_values(key, index, values) -> None:
    burst = {"p_good_to_bad": 0.05, "p_bad_to_good": 0.5, "loss_bad": 0.5}
    refused, accepted = values
    for value, ok in [(v, False) for v in refused + NOT_NUMBERS] + [(v, True)
                                                                     for v in accepted]:
        try:
            ec.scenario_from_dict({**BASE, "radio": {"loss": 0.1,
                                                     "burst": {**burst, key: value}}})
            in_yaml = True
        except ec.ConfigError:
            in_yaml = False
        values_ = [burst["p_good_to_bad"], burst["p_bad_to_good"], burst["loss_bad"]]
        values_[index] = value
        try:
            ChannelParams(loss=0.1, burst=tuple(values_))
            in_python = True
        except ec.ConfigError:
            in_python = False
        assert in_yaml == in_python == ok, (key, value)


def test_no_sensing_check_runs_per_step_of_a_laser_run(checks_during) -> None:
    """The dataclasses are built when a run starts; a run 3x as long checks no more."""
    sc = ec.load_scenario("paper-fig4")
    counts = [checks_during(lambda d=duration: ec.simulate(
        sc.replace(duration=d), localization="laser", seed=1)) for duration in (1.0, 3.0)]
    assert counts[0] == counts[1] > 0
