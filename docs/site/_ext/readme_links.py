"""Links of the included README (and CHANGELOG) that point at repository files, pointed at
the site's pages for them instead: on GitHub or in a clone the README links the files, in
the site the pages that show them."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx

#: Repository file -> the site page that shows it.
PAGES = {"docs/architecture.md": "architecture.md", "CHANGELOG.md": "changelog.md",
         "LICENSE": "citing.md", "CITATION.cff": "citing.md"}
INCLUDED = ("README.md", "CHANGELOG.md")


def site_links(text: str) -> str:
    """``[text](FILE)`` with ``FILE`` one of :data:`PAGES` becomes ``[text](PAGE)``."""
    targets = "|".join(re.escape(k) for k in PAGES)
    return re.sub(rf"\]\(({targets})\)", lambda m: f"]({PAGES[m.group(1)]})", text)


def _on_include_read(app: Sphinx, relative_path: Path, parent_docname: str,
                     content: list[str]) -> None:
    if Path(relative_path).name in INCLUDED:
        content[0] = site_links(content[0])


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("include-read", _on_include_read)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
