"""Executed notebooks for the site: every ``notebooks/*.py`` (jupytext percent format)
run headless in its quick mode by the report's own pipeline
(:func:`analysis.report.notebooks.execute`: widgets drawn statically, LaTeX as MathML),
written as ``.ipynb`` into the site's ``notebooks/`` folder for myst-nb, which renders
them without executing anything.

Executions are cached under ``encircle_notebook_cache`` (default ``docs/_build/.notebooks``),
keyed by the notebook's text and every Python source of the packages it runs, so a
rebuild re-executes only what changed; notebooks run two at a time. A notebook that fails
stops the build with one line naming it.
"""

from __future__ import annotations

import hashlib
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx
from sphinx.errors import ExtensionError
from sphinx.util import logging

LOG = logging.getLogger(__name__)
ROOT = Path(__file__).resolve().parents[3]
PACKAGES = ("encircle_core", "analysis", "proofs")
WORKERS = 2


def code_digest(root: Path = ROOT) -> str:
    """sha256 over the packages' Python sources (paths and contents), in path order."""
    h = hashlib.sha256()
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            h.update(path.relative_to(root).as_posix().encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def cache_key(notebook: Path, digest: str) -> str:
    """The cache entry of ``notebook`` run against code of ``digest`` (quick mode)."""
    return hashlib.sha256(b"quick\0" + digest.encode() + b"\0"
                          + notebook.read_bytes()).hexdigest()[:32]


def execute_to_json(path: str) -> str:
    """Execute one notebook in quick mode, add MathML, return it as ``.ipynb`` text (runs
    in a worker process)."""
    import nbformat

    from analysis.report.notebooks import execute, mathml_notebook

    nb = execute(Path(path), quick=True)
    mathml_notebook(nb)
    return nbformat.writes(nb)


def write_notebooks(source: Path, target: Path, cache: Path) -> dict[str, bool]:
    """Executed copies of every ``source/*.py`` as ``target/NAME.ipynb``; returns, per
    notebook, whether its execution came from ``cache``.

    Raises
    ------
    ExtensionError
        A notebook failed to execute (the message names it) or none was found.
    """
    from analysis.report.notebooks import NotebookError

    paths = sorted(source.glob("*.py"))
    if not paths:
        raise ExtensionError(f"no notebook (*.py) in {source}")
    digest = code_digest()
    cache.mkdir(parents=True, exist_ok=True)
    target.mkdir(parents=True, exist_ok=True)
    entries = {p: cache / f"{p.stem}-{cache_key(p, digest)}.ipynb" for p in paths}
    todo = [p for p, entry in entries.items() if not entry.is_file()]
    if todo:
        LOG.info(f"executing {len(todo)} notebook(s) in quick mode: "
                 f"{', '.join(p.stem for p in todo)}")
        with ProcessPoolExecutor(max_workers=min(WORKERS, len(todo))) as pool:
            jobs = {p: pool.submit(execute_to_json, str(p)) for p in todo}
            for p, job in jobs.items():
                try:
                    text = job.result()
                except NotebookError as exc:
                    raise ExtensionError(str(exc)) from None
                tmp = entries[p].with_suffix(".tmp")
                tmp.write_text(text, encoding="utf-8")
                os.replace(tmp, entries[p])
    for stale in target.glob("*.ipynb"):  # notebooks removed since the last build
        if stale.stem not in {p.stem for p in paths}:
            stale.unlink()
    for p, entry in entries.items():
        out = target / f"{p.stem}.ipynb"
        tmp = out.with_suffix(".tmp")
        tmp.write_bytes(entry.read_bytes())
        os.replace(tmp, out)
    return {p.stem: p not in todo for p in paths}


def _on_builder_inited(app: Sphinx) -> None:
    source = Path(app.config.encircle_notebook_dir or ROOT / "notebooks")
    cache = Path(app.config.encircle_notebook_cache
                 or Path(app.outdir).parent / ".notebooks")
    reused = write_notebooks(source, Path(app.srcdir) / "notebooks", cache)
    LOG.info(f"notebooks: {sum(reused.values())} of {len(reused)} reused from {cache}")


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_config_value("encircle_notebook_dir", "", "env")
    app.add_config_value("encircle_notebook_cache", "", "env")
    app.connect("builder-inited", _on_builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
