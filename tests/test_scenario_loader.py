"""Property tests of the scenario loader: valid scenarios round-trip through YAML, and any
corruption of a valid scenario is either accepted or reported as a ConfigError (never
another exception)."""

import math

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import builtin_text, parse_scenario, scenario_from_dict

BASE = yaml.safe_load(builtin_text("paper-fig4"))


@st.composite
def scenarios(draw):
    n = draw(st.integers(1, 6))
    radius = draw(st.floats(0.2, 2.0))
    angles = np.sort(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n)))
    robots = []
    for k, a in enumerate(angles):
        r = radius + 0.5 + 0.3 * k  # distinct radii: never on each other or the target
        robots.append({"id": k, "pose": [r * math.cos(a), r * math.sin(a),
                                         draw(st.floats(-3, 3))]})
    version = draw(st.sampled_from([1, 2, 3]))
    planner = {"version": version, "R": radius, "K_rho": draw(st.floats(0.01, 1)),
               "K_phi": draw(st.floats(0.01, 1))}
    if version == 1:
        planner["Omega"] = draw(st.floats(0.01, 1))
    elif version == 2:
        planner["s"] = draw(st.floats(1, 100))
    else:
        planner["K_Omega"] = draw(st.floats(0.01, 1))
        planner["xi"] = {0: draw(st.floats(0.01, 0.5))}
    return {"name": "prop", "duration": draw(st.floats(0.1, 100)), "planner": planner,
            "robots": robots}


@settings(max_examples=60, deadline=None)
@given(scenarios())
@pytest.mark.slow
def test_valid_scenarios_round_trip(data):
    sc = scenario_from_dict(data)
    again = parse_scenario(yaml.safe_dump(sc.model_dump(mode="json")))
    assert again == sc


leaf_values = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.text(max_size=5),
                        st.floats(allow_nan=True, allow_infinity=True),
                        st.lists(st.integers(), max_size=3))


def paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,)
            yield from paths(v, prefix + (i,))


ALL_PATHS = list(paths(BASE))


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(st.sampled_from(ALL_PATHS), leaf_values)
def test_corruptions_are_config_errors(path, value):
    data = yaml.safe_load(builtin_text("paper-fig4"))
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    try:
        scenario_from_dict(data)
    except ConfigError as exc:
        msg = str(exc)
        assert msg and all(line.strip() for line in msg.splitlines())  # one line a problem
