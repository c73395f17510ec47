"""The test lanes: which Hypothesis profile a run loads (derandomized in CI, random for a
developer), and the quick lane ``make check`` (lint and the tests not marked slow)."""

from __future__ import annotations

import os
import re
from pathlib import Path

from conftest import hypothesis_profile
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_derandomized_profile_and_a_developer_the_random_one():
    assert hypothesis_profile({"CI": "true"}) == "ci"
    assert hypothesis_profile({"CI": "1"}) == "ci"
    for dev in ({}, {"CI": ""}, {"CI": "false"}, {"CI": "0"}):
        assert hypothesis_profile(dev) == "dev", dev
    assert hypothesis_profile({"CI": "true", "HYPOTHESIS_PROFILE": "dev"}) == "dev"
    assert hypothesis_profile({"HYPOTHESIS_PROFILE": "ci"}) == "ci"
    assert settings.get_current_profile_name() == hypothesis_profile(dict(os.environ))
    ci = settings.get_profile("ci")
    assert ci.derandomize and ci.database is None and ci.print_blob and ci.deadline is None
    dev = settings.get_profile("dev")
    assert not dev.derandomize and dev.database is not None


def test_make_check_lints_and_runs_the_tests_not_marked_slow():
    make = (ROOT / "Makefile").read_text()
    recipe = re.search(r"^check:.*\n((?:\t.*\n)+)", make, re.M)
    assert recipe, "no check target"
    lines = recipe.group(1)
    assert "ruff check ." in lines
    assert re.search(r"pytest .*-m \"not slow\"", lines), lines
    assert "make check" in (ROOT / "README.md").read_text()
