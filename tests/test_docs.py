"""The documentation site: its generated pages follow their one source (the scenario
models, the parser, ``__all__``), its math needs no network, and a build of the site with
a small notebook reads offline in a real browser."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "docs" / "site"
sys.path.insert(0, str(SITE / "_ext"))

import cli_reference  # noqa: E402
import executed_notebooks  # noqa: E402
import front_door  # noqa: E402
import mathml_math  # noqa: E402
import scenario_schema  # noqa: E402


def test_schema_page_has_a_row_for_every_key_of_every_scenario_model() -> None:
    from encircle_core.sim.scenario import Scenario

    schema = Scenario.model_json_schema()
    text = scenario_schema.schema_rst()
    models = {schema["title"]: schema, **schema["$defs"]}
    assert len(models) > 10
    for name, model in models.items():
        section = text.split(f".. _schema-{name.lower()}:", 1)[1].split("\n.. _schema-")[0]
        for key in model.get("properties", {}):
            assert f"   * - ``{key}``" in section, f"{name}.{key}"


def test_schema_page_shows_types_defaults_and_bounds() -> None:
    text = scenario_schema.schema_rst()
    planner = text.split(".. _schema-plannerconfig:", 1)[1].split("\n.. _schema-")[0]
    assert "``K_phi``\n     - number\n     - required\n     - > 0" in planner
    radio = text.split(".. _schema-radioconfig:", 1)[1].split("\n.. _schema-")[0]
    assert "``loss``\n     - number\n     - ``0.0``\n     - >= 0, < 1" in radio
    assert ":ref:`BurstConfig <schema-burstconfig>` or null" in radio
    target = text.split(".. _schema-targetconfig:", 1)[1].split("\n.. _schema-")[0]
    assert "``position``\n     - list of number\n     - ``[0.0, 0.0]``" in target  # a factory
    top = text.split(".. _schema-scenario:", 1)[1].split("\n.. _schema-")[0]
    assert "``radio``\n     - :ref:`RadioConfig <schema-radioconfig>`\n     - its section's" in top


def test_cli_page_covers_every_command_with_its_help_as_plain_text() -> None:
    import argparse

    from analysis.cli import COMMANDS

    parser = cli_reference.parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert set(COMMANDS) <= set(sub.choices)
    epilog = sub.choices["certify"].epilog
    assert r"\|e(t)\|" in epilog and "|e(t)|" not in epilog.replace(r"\|", "")
    assert any(a.option_strings == ["--version"] for a in parser._actions)


def test_api_page_documents_every_public_name_by_its_kind() -> None:
    import encircle_core as ec

    lines = front_door.entries_rst("encircle_core")
    for name in ec.__all__:
        assert any(line.endswith(f":: encircle_core.{name}") for line in lines), name
    assert ".. autoclass:: encircle_core.Scenario" in lines
    assert ".. autofunction:: encircle_core.simulate" in lines
    assert ".. py:data:: encircle_core.LOCALIZATION_MODES" in lines
    gains = lines.index(".. py:data:: encircle_core.GAIN_NAMES")
    assert "Gains by their scenario names" in lines[gains + 2]  # its #: comment


def test_math_renders_as_mathml_and_a_refused_formula_stays_visible() -> None:
    got = mathml_math._mathml(r"\frac{a}{b}", display=False)
    assert got.startswith("<math") and "<mfrac>" in got
    assert mathml_math._mathml(r"\frac{a}{", display=True) == r"<code>\frac{a}{</code>"


def test_notebook_cache_key_changes_with_the_notebook_and_the_code(tmp_path: Path) -> None:
    nb = tmp_path / "n.py"
    nb.write_text("# %%\nprint(1)\n")
    key = executed_notebooks.cache_key(nb, "code-a")
    assert key == executed_notebooks.cache_key(nb, "code-a")
    assert key != executed_notebooks.cache_key(nb, "code-b")
    nb.write_text("# %%\nprint(2)\n")
    assert key != executed_notebooks.cache_key(nb, "code-a")
    pkg = tmp_path / "encircle_core"
    pkg.mkdir()
    (pkg / "m.py").write_text("x = 1\n")
    before = executed_notebooks.code_digest(tmp_path)
    (pkg / "m.py").write_text("x = 2\n")
    assert executed_notebooks.code_digest(tmp_path) != before


TINY_NOTEBOOK = '''# %% [markdown]
# # A tiny notebook
# The radius $\\frac{R}{2}$ of the built-in scenario:

# %%
import encircle_core as ec

print("radius", ec.load_scenario("paper-fig4").planner.R)
'''


@pytest.fixture(scope="module")
def small_site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site built from a copy of its sources, with one small notebook instead of
    ``notebooks/`` (the real ones take minutes; ``make docs`` builds those)."""
    tmp = tmp_path_factory.mktemp("site")
    for rel in ("README.md", "CHANGELOG.md", "CITATION.cff", "LICENSE",
                "docs/architecture.md", "docs/paper-fig4-trajectories.png"):
        (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, tmp / rel)
    shutil.copytree(SITE, tmp / "docs/site",
                    ignore=shutil.ignore_patterns("*.ipynb", "__pycache__"))
    (tmp / "nb").mkdir()
    (tmp / "nb/tiny.py").write_text(TINY_NOTEBOOK)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT),
                                                         os.environ.get("PYTHONPATH", "")])}
    res = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-q",
                          "-D", f"encircle_notebook_dir={tmp / 'nb'}",
                          str(tmp / "docs/site"), str(tmp / "html")],
                         capture_output=True, text=True, env=env, timeout=900)
    assert res.returncode == 0, res.stderr[-3000:]
    warnings = [ln for ln in res.stderr.splitlines() if "WARNING" in ln and
                "IPKernelApp" not in ln]
    assert warnings == []
    return tmp / "html"


@pytest.mark.slow
def test_site_has_every_page_and_the_executed_notebook(small_site: Path) -> None:
    for page in ("index", "readme", "architecture", "api", "schema", "cli", "notebooks",
                 "changelog", "citing", "notebooks/tiny"):
        assert (small_site / f"{page}.html").is_file(), page
    tiny = (small_site / "notebooks/tiny.html").read_text()
    assert "radius 0.5" in tiny and "<mfrac>" in tiny  # executed, its LaTeX as MathML
    assert "encircle_core.simulate" in (small_site / "api.html").read_text()
    assert "paper-fig4-trajectories.png" in (small_site / "readme.html").read_text()
    assert "with_gains" in (small_site / "api.html").read_text()
    schema = (small_site / "schema.html").read_text()  # rendered as tables, not as text
    assert schema.count("<table") > 10 and "list-table" not in schema
    assert '<a class="reference internal" href="#schema-radioconfig">' in schema


def test_site_pages_load_nothing_from_the_network(small_site: Path) -> None:
    for page in small_site.rglob("*.html"):
        text = page.read_text()
        for attr in ('src="http', "src='http", 'rel="stylesheet" href="http'):
            assert attr not in text, f"{page.name}: {attr}"
        # no MathJax script or configuration (the prose may name it)
        assert not re.search(r"<script[^>]*mathjax|MathJax\s*=|window\.MathJax", text,
                             re.IGNORECASE), page.name


def _chromium() -> str | None:
    from analysis.report.browser_check import find_chromium

    return find_chromium()


# Without Chromium this skips and says so on a developer's machine; in CI (.ci/run installs
# Chromium first) a missing browser is a failure.
@pytest.mark.skipif(_chromium() is None and not os.environ.get("CI"),
                    reason="Chromium is not installed (apt-get install chromium; .ci/run "
                           "installs it)")
@pytest.mark.slow
def test_site_passes_the_browser_check(small_site: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    from analysis.report.browser_check import main as check

    assert check([str(small_site)]) == 0, capsys.readouterr().out
    out = capsys.readouterr().out
    assert "schema.html: " in out and "notebooks/tiny.html: " in out
    assert "0 with problems" in out
