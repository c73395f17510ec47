"""The release: the version from the metadata, the citation file, the extras layout, the
runtime working with the runtime's dependencies alone, and a wheel that carries the
built-in scenarios."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from functools import cache
from importlib import metadata
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
SELF = canonicalize_name(PROJECT["name"])
PAPER = "Distributed Target Localization and Encirclement with a Multi-Robot System"


def _extra_requirements(extra: str, seen: set[str] | None = None) -> list[Requirement]:
    """The requirements of one extra, its ``encircle[...]`` references expanded."""
    seen = set() if seen is None else seen
    if extra in seen:
        return []
    seen.add(extra)
    out: list[Requirement] = []
    for text in PROJECT["optional-dependencies"][extra]:
        req = Requirement(text)
        if canonicalize_name(req.name) == SELF:
            for inner in sorted(req.extras):
                out += _extra_requirements(inner, seen)
        else:
            out.append(req)
    return out


def _installed_closure(names: set[str]) -> set[str]:
    """``names`` and every distribution they require, as installed (markers evaluated)."""
    seen: set[str] = set()
    todo = list(names)
    while todo:
        name = canonicalize_name(todo.pop())
        if name in seen:
            continue
        seen.add(name)
        try:
            requires = metadata.requires(name) or []
        except metadata.PackageNotFoundError:
            continue
        for text in requires:
            req = Requirement(text)
            if req.marker is None or req.marker.evaluate({"extra": ""}):
                todo.append(req.name)
    return seen


@cache
def blocked_modules() -> list[str]:
    """Top-level import names of every distribution the extras bring and the runtime does
    not (from pyproject.toml and the installed metadata; no list typed here)."""
    runtime = _installed_closure({Requirement(r).name for r in PROJECT["dependencies"]})
    extras = _installed_closure({r.name for extra in PROJECT["optional-dependencies"]
                                 for r in _extra_requirements(extra)})
    only_extras = extras - runtime
    out = set()
    for module, dists in metadata.packages_distributions().items():
        owners = {canonicalize_name(d) for d in dists}
        if owners & only_extras and not owners & runtime:
            out.add(module)
    return sorted(out)


# Runs in a fresh interpreter: refuse the blocked packages, then run the given code.
BLOCKER = """
import importlib.abc, json, os, sys
BLOCKED = set(json.loads(os.environ["ENCIRCLE_TEST_BLOCKED"]))
class Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r} (blocked)", name=name)
        return None
sys.meta_path.insert(0, Blocker())
PRELOADED = set(sys.modules)  # site's .pth hooks ran before the blocker
"""


def run_runtime_only(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``code`` in a subprocess that can import the runtime's packages only."""
    env = {**os.environ, "ENCIRCLE_TEST_BLOCKED": json.dumps(blocked_modules()),
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-c", BLOCKER + code], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_blocked_modules_are_the_extras_not_the_runtime() -> None:
    blocked = set(blocked_modules())
    assert {"sympy", "cvxpy", "casadi", "matplotlib", "dask", "nbclient", "sphinx"} <= blocked
    assert not {"numpy", "scipy", "yaml", "pydantic", "numba"} & blocked


@pytest.mark.slow
def test_runtime_simulates_both_localization_modes_without_any_extra(tmp_path: Path) -> None:
    code = """
import encircle_core as ec
from analysis.cli import main
for blocked in ("matplotlib", "sympy", "cvxpy"):  # the blocker is in force
    try:
        __import__(blocked)
    except ModuleNotFoundError:
        pass
    else:
        raise SystemExit(f"{blocked} was importable")
sc = ec.load_scenario("paper-fig4")
for mode in ("ideal", "laser"):
    run = ec.simulate(sc, duration=3.0, localization=mode, seed=1)
    pose = run.arrays["pose"][:, run.arrays["active"][0]]
    assert run.scenario.duration == 3.0 and pose.shape[0] > 10, mode
    assert (pose == pose).all(), mode  # no NaN for the robots active from the start
    print(mode, "ok", pose.shape)
code = main(["simulate", "paper-fig4", "--duration", "3", "--out", "run"])
open("gains.json", "w").write('{"gains": {"K_phi": 0.2}}')  # as `encircle design` writes
code += main(["simulate", "paper-fig4", "--duration", "3", "--localization", "ideal",
              "--gains", "gains.json", "--out", "run-gains"])
leaked = sorted({m.partition(".")[0] for m in set(sys.modules) - PRELOADED} & BLOCKED)
print("exit", code, "leaked", leaked)
"""
    res = run_runtime_only(code, tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "ideal ok" in res.stdout and "laser ok" in res.stdout
    assert "exit 0 leaked []" in res.stdout
    assert (tmp_path / "run" / "run.npz").is_file() and (tmp_path / "run" / "run.json").is_file()
    ran = json.loads((tmp_path / "run-gains" / "run.json").read_text())
    assert ran["scenario"]["planner"]["K_phi"] == 0.2


@pytest.mark.parametrize(("argv", "needs"), [
    (["plot", "somewhere"], "the 'plot' extra: pip install \"encircle[plot]\""),
    (["verify", "--json", "claims.json"],
     "the 'verify' extra: pip install \"encircle[verify]\""),
    (["simulate", "paper-fig4", "--duration", "3", "--plot", "--out", "run"],
     "the 'plot' extra: pip install \"encircle[plot]\""),
    (["certify", "--version", "1", "--n", "3", "--default-gains", "--out", "P.npz"],
     "the 'verify' extra: pip install \"encircle[verify]\""),
    (["campaign", "--fault", "kidnap", "--seeds", "1", "--executor", "dask", "--out", "c"],
     "the 'plot' and 'dask' extras: pip install \"encircle[plot,dask]\""),
])
@pytest.mark.slow
def test_command_without_its_extra_names_the_extra_in_one_line(
        argv: list[str], needs: str, tmp_path: Path) -> None:
    code = f"from analysis.cli import main\nsys.exit(main({argv!r}))\n"
    res = run_runtime_only(code, tmp_path)
    assert res.returncode == 2, res.stderr[-3000:]
    assert res.stderr == f"encircle {argv[0]} needs {needs}\n"
    assert list(tmp_path.iterdir()) == []  # refused before anything was written


@pytest.mark.slow
def test_an_extra_import_deep_in_a_command_is_named_too() -> None:
    from analysis.extras import extra_for_module

    assert str(extra_for_module("report", "nbclient.client")) == (
        "encircle report needs the 'notebooks' extra: pip install \"encircle[notebooks]\"")
    assert extra_for_module("simulate", "no_such_module_at_all") is None


def test_version_is_the_package_metadata_version() -> None:
    import encircle_core as ec
    from encircle_core.version import UNKNOWN, package_version

    assert ec.__version__ == metadata.version("encircle")
    assert "__version__" not in ec.__all__
    assert package_version("no-such-distribution-anywhere") == UNKNOWN == "0+unknown"


def test_encircle_version_prints_it_and_certify_version_stays_the_planner(
        capsys: pytest.CaptureFixture[str]) -> None:
    from analysis.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out == f"encircle {metadata.version('encircle')}\n"
    assert main(["certify", "--version", "4", "--n", "3", "--default-gains",
                 "--out", "never.npz"]) == 2
    assert "--version must be one of (1, 2, 3)" in capsys.readouterr().err


def test_citation_file_cites_the_software_and_the_paper() -> None:
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert {"cff-version", "message", "title", "authors"} <= set(cff)
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert all("name" in a or "family-names" in a for a in cff["authors"])
    assert cff["version"] == PROJECT["version"] and cff["license"] == PROJECT["license"]
    paper = cff["references"][0]
    assert paper["title"] == PAPER and paper["year"] == 2010
    assert [a["family-names"] for a in paper["authors"]] == [
        "Franchi", "Stegagno", "Di Rocco", "Oriolo"]


def test_pyproject_declares_license_authors_and_the_extras_layout() -> None:
    assert PROJECT["license"] == "BSD-3-Clause" and PROJECT["license-files"] == ["LICENSE"]
    assert "BSD 3-Clause License" in (ROOT / "LICENSE").read_text()
    assert PROJECT["authors"] == [{"name": "The encircle developers"}]
    assert any(c.startswith("Programming Language :: Python :: 3.11")
               for c in PROJECT["classifiers"])
    runtime = {canonicalize_name(Requirement(r).name) for r in PROJECT["dependencies"]}
    assert runtime == {"numpy", "scipy", "pyyaml", "pydantic", "numba"}
    extras = PROJECT["optional-dependencies"]
    assert {"plot", "verify", "design", "notebooks", "dask", "ros", "docs", "all", "test",
            "dev"} <= set(extras)
    everything = {r.name for r in _extra_requirements("all")}
    for name in set(extras) - {"all", "test", "dev"}:
        assert {r.name for r in _extra_requirements(name)} <= everything, name
    install = re.search(r"pip install .*-e '\.\[([^\]]*)\]'", (ROOT / "Makefile").read_text())
    assert install is not None and set(install.group(1).split(",")) == {"all", "test", "dev"}


@pytest.mark.slow
def test_wheel_carries_the_builtin_scenarios_and_the_license(tmp_path: Path) -> None:
    src = tmp_path / "src"
    skip = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    for package in ("encircle_core", "analysis", "proofs"):
        shutil.copytree(ROOT / package, src / package, ignore=skip)
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                          "--no-build-isolation", "--quiet", "-w", str(tmp_path / "dist"),
                          str(src)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    (wheel,) = (tmp_path / "dist").glob("encircle-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    scenarios = {Path(n).stem for n in names
                 if re.fullmatch(r"encircle_core/sim/scenarios/[^/]+\.yaml", n)}
    shipped = {p.stem for p in (ROOT / "encircle_core/sim/scenarios").glob("*.yaml")}
    assert scenarios == shipped and {"paper-fig4", "noncooperating"} <= scenarios
    meta = next(n for n in names if n.endswith(".dist-info/METADATA"))
    text = zipfile.ZipFile(wheel).read(meta).decode()
    assert "License-Expression: BSD-3-Clause" in text
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    requires = [Requirement(line.removeprefix("Requires-Dist: "))
                for line in text.splitlines() if line.startswith("Requires-Dist: ")]
    plain = {canonicalize_name(r.name) for r in requires if r.marker is None}
    assert plain == {"numpy", "scipy", "pyyaml", "pydantic", "numba"}  # pip install encircle
    assert "Provides-Extra: verify" in text and "Provides-Extra: docs" in text
