"""Sphinx configuration of the documentation site (``make docs``; docs/architecture.md,
"Release and documentation site"). Everything is local: no intersphinx, no MathJax, no
remote fonts or scripts; the notebooks are executed by ``_ext/executed_notebooks.py``."""

from __future__ import annotations

import sys
from pathlib import Path

SITE = Path(__file__).resolve().parent
ROOT = SITE.parents[1]
sys.path[:0] = [str(ROOT), str(SITE / "_ext")]

from encircle_core.version import package_version  # noqa: E402

project = "encircle"
author = "The encircle developers"
copyright = "2026, The encircle developers"
release = version = package_version()

extensions = [
    "sphinx.ext.autodoc",
    "numpydoc",
    "myst_nb",  # Markdown pages (myst-parser) and the executed notebooks
    "sphinxarg.ext",
    "scenario_schema",
    "front_door",
    "readme_links",
    "mathml_math",
    "executed_notebooks",
]
exclude_patterns = ["_build", "_ext", "**.ipynb_checkpoints"]
root_doc = "index"

# MyST: headings get anchors, so the pages' "#section" links resolve
myst_heading_anchors = 3
# the included README starts below its top heading; myst asks every domain to resolve a
# link, and sphinx-argparse's cannot answer (it warns for each one)
suppress_warnings = ["myst.header", "myst.domains"]

# notebooks: executed beforehand (quick mode), rendered as they are, no widget scripts
nb_execution_mode = "off"
nb_ipywidgets_js: dict[str, dict[str, str]] = {}
nb_merge_streams = True

# API reference from the numpydoc docstrings
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the signature shows them; numpydoc lists the parameters
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()

html_theme = "alabaster"
html_theme_options = {"font_family": "sans-serif", "head_font_family": "sans-serif",
                      "code_font_family": "monospace", "page_width": "980px",
                      "sidebar_width": "200px", "show_powered_by": False}
html_static_path = ["_static"]
html_math_renderer = "mathml"
html_copy_source = False
html_show_sourcelink = False
html_title = f"encircle {release}"
