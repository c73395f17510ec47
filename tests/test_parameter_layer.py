"""One parameter layer: the gains dataclasses' annotations are the scenario's schema, a
dataclass built in Python is checked by the same constraints, and per-robot gains are
checked once per run, not every period."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from pydantic import ValidationError

import encircle_core as ec
from encircle_core.control.dfl import TrackerGains
from encircle_core.control.exosystems import PlannerGains
from encircle_core.control.unicycle import RobotParams
from encircle_core.sim.scenario import PlannerConfig, RobotConfig, TrackerConfig

SECTIONS = [("planner", PlannerConfig, PlannerGains), ("tracker", TrackerConfig, TrackerGains),
            ("robot", RobotConfig, RobotParams)]
PROBES = [0.0, -1.0, 1e-9, 0.3, math.nan, math.inf, "0.1", True, 2, 4]  # None: a reset


@pytest.mark.parametrize(("section", "model", "cls"), SECTIONS)
def test_scenario_sections_have_the_dataclass_fields_and_defaults(section, model, cls) -> None:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    assert set(fields) <= set(model.model_fields)
    for name, f in fields.items():
        if f.default is not dataclasses.MISSING:
            assert model.model_fields[name].default == f.default, (section, name)


@pytest.mark.parametrize(("section", "model", "cls"), SECTIONS)
def test_a_field_accepts_in_the_scenario_what_the_dataclass_accepts(section, model, cls):
    base = ec.load_scenario("paper-fig4")
    for f in dataclasses.fields(cls):
        if section == "planner" and f.name != "version" and f.name not in ("R", "K_rho",
                                                                           "K_phi"):
            continue  # version-specific keys: their cross-field rules are tested apart
        for value in PROBES:
            data = {**getattr(base, section).model_dump(), f.name: value}
            try:
                model.model_validate(data)  # the section as the scenario checks it
                in_scenario = True
            except ValidationError:
                in_scenario = False
            try:
                dataclasses.replace(getattr(base, section).gains if section != "robot"
                                    else base.robot.params, **{f.name: value})
                in_python = True
            except ec.ConfigError:
                in_python = False
            assert in_scenario == in_python, (section, f.name, value)


def test_a_dataclass_built_in_python_reports_every_bad_field_at_once() -> None:
    with pytest.raises(ec.ConfigError) as info:
        PlannerGains(version=1, R=-1.0, K_rho=math.nan, K_phi="a", Omega=0.06)
    lines = str(info.value).splitlines()
    assert [line.split(":")[0] for line in lines] == ["planner.R", "planner.K_rho",
                                                      "planner.K_phi"]
    with pytest.raises(ec.ConfigError, match="robot.wheel_base: input should be greater"):
        RobotParams(wheel_base=0.0)


def test_the_version_rules_are_the_scenarios_own() -> None:
    base = ec.load_scenario("paper-fig4")
    for planner in ({"version": 2}, {"Omega": 0.0}):
        with pytest.raises(ec.ConfigError) as in_scenario:
            base.replace(planner=planner)
        with pytest.raises(ec.ConfigError) as in_python:
            dataclasses.replace(base.planner.gains, **planner)
        scenario_lines = {line.split(": ", 1)[1] for line in str(in_scenario.value).splitlines()}
        assert set(str(in_python.value).splitlines()) <= scenario_lines


def test_per_robot_values_are_refused_as_the_scalars_are() -> None:
    g = ec.load_scenario("paper-fig4").planner.gains
    with pytest.raises(ec.ConfigError) as scalar:
        dataclasses.replace(g, K_phi=-0.2)
    with pytest.raises(ec.ConfigError) as per_robot:
        g.per_robot(K_phi=np.array([0.1, -0.2]))
    assert str(per_robot.value) == f"per robot: {scalar.value}"


def test_per_robot_gains_are_checked_once_per_run_not_every_period(checks_during) -> None:
    sc = ec.load_scenario("paper-fig4").replace(
        events=[], robots=[{"id": 1, "pose": [1.2, 0.4, 2.5], "planner": {"K_phi": 0.12}},
                           {"id": 2, "pose": [-1.0, 0.9, 0.0]},
                           {"id": 3, "pose": [-0.5, -1.3, 1.0]}])
    counts = [checks_during(lambda d=duration: ec.simulate(
        sc.replace(duration=d), localization="ideal", backend="reference"))
        for duration in (2.0, 20.0)]
    assert counts[0] == counts[1] > 0  # 8x the periods, not one check more


def _version3(**forcing_keys) -> dict:
    data = ec.load_scenario("paper-fig4").model_dump(mode="python")
    data["planner"] = {"version": 3, "R": 0.5, "K_rho": 0.1, "K_phi": 0.1, "K_Omega": 0.05,
                       **forcing_keys}
    return data


def test_the_forcing_is_read_from_forcing_or_its_older_key_xi() -> None:
    new = ec.scenario_from_dict(_version3(forcing={1: 0.06}))
    old = ec.scenario_from_dict(_version3(xi={1: 0.06}))
    assert new == old and new.planner.forcing == {1: 0.06}
    assert ec.scenario_from_dict(new.model_dump(mode="python")) == new  # dumps as forcing
    assert PlannerConfig.model_validate(_version3(xi={1: 0.06})["planner"]) == new.planner
    assert new.replace(planner={"xi": {1: 0.07}}).planner.forcing == {1: 0.07}
    with pytest.raises(ec.ConfigError) as both:
        ec.scenario_from_dict(_version3(forcing={1: 0.06}, xi={1: 0.05}))
    assert ec.scenario_from_dict(_version3(forcing={}, xi={1: 0.06})) == new
    assert str(both.value) == ("<dict>: planner: forcing and xi are one key (xi its older "
                               "name); give one")


def test_the_localization_mode_is_a_scenario_field_the_run_may_override() -> None:
    from encircle_core.sim.strategies import LOCALIZATION_MODES

    field = ec.Scenario.model_fields["localization"].annotation.model_fields["mode"]
    assert set(field.annotation.__args__) == set(LOCALIZATION_MODES)
    base = ec.load_scenario("paper-fig4").replace(duration=2.0)
    ideal = base.replace(localization={"mode": "ideal"})
    assert base.localization.mode == "laser"
    assert ec.simulate(ideal).localization == "ideal"
    assert ec.simulate(ideal, localization="laser").localization == "laser"
    assert ec.simulate(base, localization="ideal").localization == "ideal"
    with pytest.raises(ec.ConfigError, match="localization.mode"):
        base.replace(localization={"mode": "gps"})
