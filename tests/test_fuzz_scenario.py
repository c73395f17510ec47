"""Fuzzing the scenario loader (hypothesis): every bad input is a ConfigError with one line
per problem, each naming its key; alias bombs, deep nesting and oversized texts are refused
before they are built.

``bad_scenarios`` draws a valid scenario (paper-fig4) with k independent faults, each known
to be exactly one problem (a bad value for a positive number, or a misspelt key), so the
expected lines are known; the other tests throw unstructured input at the loader.
"""

from __future__ import annotations

import copy
import math

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from encircle_core.errors import ConfigError
from encircle_core.sim import scenario as scn
from encircle_core.sim.scenario import builtin_text, load_scenario, parse_scenario

BASE = yaml.safe_load(builtin_text("paper-fig4"))
# positive finite numbers of paper-fig4 (one bad value -> exactly one problem)
POSITIVE = ("duration", "dt", "planner.R", "planner.K_rho", "planner.K_phi", "tracker.Kp",
            "tracker.Kd", "tracker.xi_min", "robot.wheel_base", "robot.max_wheel_speed",
            "robot.body_diameter", "radio.range")
# keys long enough that a one-letter slip stays closest to them
RENAMABLE = ("duration", "description", "record_every", "planner.K_rho", "planner.K_phi",
             "planner.Omega", "tracker.xi_min", "robot.wheel_base", "robot.max_wheel_speed",
             "robot.body_diameter", "radio.range", "radio.multihop", "target.position",
             "target.cooperating", "events")
BAD_NUMBERS = st.sampled_from([-1.0, 0.0, -0.0, -1e-300, math.nan, math.inf, -math.inf, "0.5",
                               "abc", True, False, None, [1.0], {"x": 1.0}, -7])


def _node(data, dotted):
    *head, last = dotted.split(".")
    for k in head:
        data = data[k]
    return data, last


@st.composite
def typos(draw, word):
    """A one-letter slip of ``word`` (dropped, doubled, swapped or replaced letter) that is
    not ``word`` itself."""
    i = draw(st.integers(0, len(word) - 2))
    kind = draw(st.sampled_from(["drop", "double", "swap", "replace"]))
    if kind == "drop":
        out = word[:i] + word[i + 1:]
    elif kind == "double":
        out = word[:i] + word[i] + word[i:]
    elif kind == "swap":
        out = word[:i] + word[i + 1] + word[i] + word[i + 2:]
    else:
        out = word[:i] + draw(st.sampled_from("qxz")) + word[i + 1:]
    return out if out != word else word + "x"


@st.composite
def bad_scenarios(draw):
    """``(data, expected_lines)``: paper-fig4 with 1-6 independent one-problem faults."""
    data = copy.deepcopy(BASE)
    values = draw(st.lists(st.sampled_from(POSITIVE), max_size=4, unique=True))
    names = draw(st.lists(st.sampled_from([k for k in RENAMABLE if k not in values]),
                          max_size=3, unique=True))
    if not values and not names:
        names = [draw(st.sampled_from(RENAMABLE))]
    expected = []
    for key in values:
        node, last = _node(data, key)
        node[last] = draw(BAD_NUMBERS)
        expected.append(("value", key))
    for key in names:
        node, last = _node(data, key)
        slip = draw(typos(last))
        node[slip] = node.pop(last)
        prefix = key.rsplit(".", 1)[0] + "." if "." in key else ""
        expected.append(("typo", f"unknown key '{prefix}{slip}' (did you mean {last}?)"))
    return data, expected


def check_lines(lines, expected):
    """Exactly one line per fault, each naming its key."""
    assert len(lines) == len(expected), (lines, expected)
    for kind, what in expected:
        if kind == "value":
            assert sum(line.startswith(f"{what}: ") for line in lines) == 1, (what, lines)
        else:
            assert what in lines, (what, lines)


@pytest.mark.slow
@settings(max_examples=250, deadline=None)
@given(bad_scenarios())
def test_each_fault_is_one_line_naming_its_key(case):
    data, expected = case
    with pytest.raises(ConfigError) as info:
        scn.scenario_from_dict(data, origin="f.yaml")
    lines = str(info.value).splitlines()
    assert all(line.startswith("f.yaml: ") for line in lines)
    check_lines([line.removeprefix("f.yaml: ") for line in lines], expected)


def test_the_fault_count_check_can_fail():
    """The check above flips when a line is missing or one is extra."""
    data, expected = copy.deepcopy(BASE), [("value", "planner.R"), ("value", "dt")]
    data["planner"]["R"], data["dt"] = -1.0, 0.0
    with pytest.raises(ConfigError) as info:
        scn.scenario_from_dict(data, origin="f")
    lines = [line.removeprefix("f: ") for line in str(info.value).splitlines()]
    check_lines(lines, expected)
    with pytest.raises(AssertionError):
        check_lines(lines[:1], expected)
    with pytest.raises(AssertionError):
        check_lines(lines, expected[:1])


yaml_scalars = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(),
                         st.text(max_size=20))
yaml_trees = st.recursive(yaml_scalars, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.dictionaries(st.text(max_size=12), kids, max_size=4)),
    max_leaves=20)


def check_config_error(text, origin="fz"):
    try:
        parse_scenario(text, origin=origin)
    except ConfigError as exc:
        lines = str(exc).splitlines()
        assert 1 <= len(lines) <= scn.MAX_PROBLEMS
        assert all(line.startswith(f"{origin}: ") and len(line) < 400 for line in lines), lines
        return lines
    raise AssertionError("accepted")


@pytest.mark.slow
@settings(max_examples=120, deadline=None)
@given(yaml_trees)
def test_arbitrary_yaml_documents_are_config_errors(tree):
    check_config_error(yaml.safe_dump(tree))


@pytest.mark.slow
@settings(max_examples=120, deadline=None)
@given(st.text(max_size=300))
def test_arbitrary_text_is_a_config_error(text):
    check_config_error(text)


@settings(max_examples=60, deadline=None)
@given(st.dictionaries(st.sampled_from(sorted(BASE)), yaml_trees, min_size=1, max_size=5))
def test_known_keys_with_arbitrary_values_are_config_errors(changes):
    data = copy.deepcopy(BASE)
    data.update(changes)
    try:
        scn.scenario_from_dict(data, origin="fz")
    except ConfigError as exc:
        assert all(line.startswith("fz: ") for line in str(exc).splitlines())


def billion_laughs(levels: int = 9, width: int = 9) -> str:
    lines = ['lol0: &lol0 "lol"']
    for k in range(1, levels + 1):
        refs = ", ".join([f"*lol{k - 1}"] * width)
        lines.append(f"lol{k}: &lol{k} [{refs}]")
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_refused():
    with pytest.raises(ConfigError, match="expands to more than 20000 nodes"):
        parse_scenario(billion_laughs(), origin="bomb.yaml")


def test_small_alias_use_is_accepted():
    """Aliases themselves are fine: paper-fig4 with a shared pose anchor loads."""
    text = builtin_text("paper-fig4").replace("pose: [1.2, 0.4, 2.5]", "pose: &p [1.2, 0.4, 2.5]")
    text = text.replace("active: false}", "active: false}\nextra_pose: *p")
    with pytest.raises(ConfigError, match="unknown key 'extra_pose'"):
        parse_scenario(text)  # built through the alias, then rejected as an unknown key


def test_recursive_alias_is_refused():
    with pytest.raises(ConfigError, match="contains itself"):
        parse_scenario("robots: &r [*r]\n")


def test_deep_nesting_is_refused():
    with pytest.raises(ConfigError, match="nests deeper than"):
        parse_scenario("robots: " + "[" * 500 + "]" * 500 + "\n")


def test_oversized_text_is_refused():
    text = builtin_text("paper-fig4") + "#" * scn.MAX_SCENARIO_BYTES
    with pytest.raises(ConfigError, match="more than the 131072 accepted"):
        parse_scenario(text, origin="big")


def test_oversized_file_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.yaml"
    with path.open("wb") as fh:  # sparse: 2 GB of zeros that is never read
        fh.truncate(2 * 1024**3)
    with pytest.raises(ConfigError, match="2147483648 bytes"):
        load_scenario(str(path))


def test_binary_file_is_a_config_error(tmp_path):
    path = tmp_path / "bin.yaml"
    path.write_bytes(b"name: \xff\xfe\x00garbage\n")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_scenario(str(path))
