"""The mutation operators, the import hook and the module maps of ``encircle mutate``."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.mutate import mapping
from analysis.mutate.hook import MODULE_VAR, SOURCE_VAR
from analysis.mutate.operators import OPERATORS, enumerate_sites, find_site, mutate_source
from analysis.mutate.runner import document, select_sites

TOY = '''"""A module docstring, 2 - 1, never mutated."""
import numpy as np


def rate(a: float, b: float = 2.0) -> float:
    """A docstring with 1/2 in it."""
    x = -a + b * 0.5
    if a < b:
        x = x / 2
    y = np.arctan2(a, b)
    return x ** 2 - y + np.zeros(3)[0] + TABLE[a] + 1e-12
'''


def _pairs(source: str) -> set[tuple[str, str, str]]:
    return {(s.operator, s.original, s.replacement) for s in enumerate_sites(source)}


def test_each_operator_produces_its_mutation() -> None:
    pairs = _pairs(TOY)
    expected = {
        ("sign", "-a", "a"),
        ("arithmetic", "-a + b * 0.5", "-a - b * 0.5"),
        ("arithmetic", "b * 0.5", "b / 0.5"),
        ("constant", "0.5", "1.0"),
        ("constant", "2", "1"),
        ("comparison", "a < b", "a >= b"),
        ("arithmetic", "x ** 2", "x * 2"),
        ("sign", "x ** 2 - y", "x ** 2 + y"),
        ("index", "np.zeros(3)[0]", "np.zeros(3)[1]"),
        ("index", "TABLE[a]", "TABLE[a + 1]"),
        ("swap_args", "np.arctan2(a, b)", "np.arctan2(b, a)"),
    }
    assert expected <= pairs, expected - pairs
    assert {op for op, _, _ in pairs} == set(OPERATORS)


def test_docstrings_annotations_and_tolerances_are_not_mutated() -> None:
    sites = enumerate_sites(TOY)
    assert all(s.line > 1 for s in sites)  # the module docstring
    assert not any("docstring" in s.original for s in sites)
    assert not any(s.original == "1e-12" for s in sites)
    assert not any(s.original == "float" for s in sites)
    assert ("constant", "2.0", "1.0") in _pairs(TOY)  # a default value is code


def test_every_mutant_changes_one_node_and_compiles() -> None:
    original = ast.dump(ast.parse(TOY))
    for s in enumerate_sites(TOY):
        text = mutate_source(TOY, s.index, s.operator, s.variant)
        compile(text, "toy", "exec")
        assert ast.dump(ast.parse(text)) != original, s
        assert s.replacement in " ".join(text.split()), s


def test_a_site_that_is_not_there_is_refused() -> None:
    s = next(s for s in enumerate_sites(TOY) if s.operator == "constant")
    with pytest.raises(ValueError, match="no comparison mutant"):
        mutate_source(TOY, s.index, "comparison", 0)
    with pytest.raises(ValueError, match="no node"):
        mutate_source(TOY, 10_000, "constant", 0)


def test_find_site_names_a_mutant_by_its_text() -> None:
    s = find_site(TOY, "constant", "2", "1", line_contains="x = x / 2")
    assert s.line == 9
    with pytest.raises(LookupError):
        find_site(TOY, "constant", "7", "14")


def test_the_hook_serves_the_mutant_for_that_module_only(tmp_path: Path) -> None:
    pkg = tmp_path / "src"
    pkg.mkdir()
    (pkg / "toy_a.py").write_text("def f():\n    return 1 + 2\n")
    (pkg / "toy_b.py").write_text("def g():\n    return 1 + 2\n")
    hook = tmp_path / "hook"
    hook.mkdir()
    shutil.copy(Path(mapping.ROOT) / "analysis/mutate/hook.py", hook / "sitecustomize.py")
    site = find_site((pkg / "toy_a.py").read_text(), "arithmetic", "1 + 2", "1 - 2")
    mutated = tmp_path / "mutant.py"
    mutated.write_text(mutate_source((pkg / "toy_a.py").read_text(), site.index,
                                     site.operator, site.variant))
    env = {**os.environ, "PYTHONPATH": f"{hook}{os.pathsep}{pkg}", MODULE_VAR: "toy_a",
           SOURCE_VAR: str(mutated)}
    out = subprocess.run([sys.executable, "-c", "import toy_a, toy_b; "
                          "print(toy_a.f(), toy_b.g(), toy_a.__file__)"],
                         env=env, capture_output=True, text=True, check=True).stdout.split()
    assert out[:2] == ["-1", "3"]
    assert out[2] == str(pkg / "toy_a.py")  # files beside the module are still found
    assert (pkg / "toy_a.py").read_text() == "def f():\n    return 1 + 2\n"


@pytest.mark.slow
def test_module_maps_are_computed_from_the_code() -> None:
    targets = mapping.target_files()
    assert "proofs/ordering.py" in targets and "encircle_core/control/exosystems.py" in targets
    assert not any(t.endswith("__init__.py") for t in targets)
    assert "tests/test_order_counterexamples.py" in mapping.tests_for("proofs/ordering.py")
    direct = mapping.tests_for("encircle_core/control/flatness.py", direct_only=True)
    assert "tests/test_flatness.py" in direct
    assert set(direct) < set(mapping.tests_for("encircle_core/control/flatness.py"))
    # a name taken from a package reaches its defining module directly (MultiEKF from
    # encircle_core.localization), and one kernel module reaches all (numba inlines)
    ekf = mapping.tests_for("encircle_core/localization/multi_ekf.py", direct_only=True)
    assert "tests/test_multi_ekf.py" in ekf
    assert "encircle_core/localization/multi_ekf.py" not in \
        mapping._imports_of("tests/test_multi_ekf.py")
    kernel = mapping.tests_for("encircle_core/kernel/control.py", direct_only=True)
    assert "tests/test_kernel.py" in kernel
    assert "tests/test_scene.py" not in kernel
    files = {"a": ["proofs/ordering.py"], "b": ["encircle_core/kernel/ideal_loop.py"],
             "c": ["proofs/dfl.py"]}
    assert mapping.claims_for("proofs/ordering.py", files) == ["a"]
    assert mapping.claims_for("encircle_core/kernel/ring.py", files) == ["b"]  # numba rule
    assert mapping.numba_sensitive("encircle_core/kernel/ring.py")
    assert not mapping.numba_sensitive("encircle_core/control/exosystems.py")


def test_selection_spreads_over_each_file_and_is_repeatable() -> None:
    a = select_sites(["proofs/ordering.py"], 4)
    assert a == select_sites(["proofs/ordering.py"], 4)
    lines = [s.line for _, s in a]
    assert len(lines) == 4 and lines == sorted(lines) and lines[-1] - lines[0] > 50
    assert len(select_sites(["proofs/ordering.py"], 4, extra=("proofs/ordering.py",))) == 5


def test_scores_leave_equivalent_mutants_out() -> None:
    def rec(file: str, claims: list[str], tests: list[str], eq: str | None = None) -> dict:
        return {"file": file, "line": 1, "operator": "sign", "original": "-x",
                "replacement": "x", "killed_by_claims": claims, "killed_by_tests": tests,
                "equivalent": eq}

    doc = document([rec("a.py", ["c"], []), rec("a.py", [], ["t"]), rec("a.py", [], []),
                    rec("b.py", [], [], "x is always 0")])
    assert doc["score_claims"] == round(1 / 3, 4) and doc["score_all"] == round(2 / 3, 4)
    assert doc["per_module"]["b.py"]["score_all"] is None
    assert [s["file"] for s in doc["survivors"]] == ["a.py"]


def test_a_mutants_claims_run_cheapest_first_with_each_group_together() -> None:
    from analysis.mutate.runner import cheapest_first

    base = {"a": {"seconds": 5.0}, "b": {"seconds": 1.0}, "g1": {"seconds": 0.5},
            "g2": {"seconds": 9.0}, "c": {"seconds": 2.0}}
    groups = {"g1": "run", "g2": "run", "a": None, "b": None, "c": None}
    # the group (9.5 s) goes last and keeps its registry order, so g1 pays its shared run
    assert cheapest_first(["g1", "a", "b", "g2", "c"], groups, base) == \
        ["b", "c", "a", "g1", "g2"]
