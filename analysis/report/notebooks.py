"""Section 6: every notebook of ``notebooks/`` (jupytext percent ``.py`` files), executed
headless and written as an HTML page under ``notebooks/`` of the report.

Pipeline: jupytext reads the ``.py`` file, nbclient executes it in a fresh kernel,
nbconvert's ``HTMLExporter`` writes the page.

Choices:

* The kernel is this very interpreter (a kernel spec written to a temporary folder), so the
  pages show the code of this checkout whatever kernels the user has installed.
* The kernel's working directory is a temporary folder, deleted afterwards; its environment
  is ours plus ``MPLBACKEND=Agg`` and, for ``encircle report --quick``,
  ``ENCIRCLE_NOTEBOOK_QUICK=1`` (the notebooks' documented quick mode).
* The pages must read offline: the lab template is used without its remote scripts
  (require.js, MathJax, mermaid and the widget renderer from a CDN) and without the saved
  widget state; figures are embedded in the page as PNG.
* A notebook that fails to execute fails the whole build, with one line naming it: a
  report that silently lacks a page is worse than no new report.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from analysis.report.base import Context, SectionResult, code_span, escape_md, table

TITLE = "6. Notebooks"
TIMEOUT = 600  # seconds per cell
KERNEL = "encircle-report-python"
# The lab page without anything fetched from the network.
OFFLINE_TEMPLATE = """{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{%- block html_head_js_mathjax -%}{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
{% block jupyter_widgets %}{% endblock jupyter_widgets %}
"""


class NotebookError(RuntimeError):
    """A notebook failed to execute; the message is one line naming it."""


def notebook_dir() -> Path:
    """The repository's ``notebooks/`` folder."""
    return Path(__file__).resolve().parents[2] / "notebooks"


def _kernel_spec(folder: Path) -> None:
    spec = folder / "kernels" / KERNEL
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "encircle report", "language": "python"}))


def execute(path: Path, quick: bool) -> Any:
    """Read the jupytext notebook ``path`` and execute it; returns the executed notebook.

    Raises
    ------
    NotebookError
        A cell raised (the message names the notebook and the error) or timed out.
    """
    import jupytext
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import KernelManager
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    nb = jupytext.read(path)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if quick:
        env["ENCIRCLE_NOTEBOOK_QUICK"] = "1"
    else:
        env.pop("ENCIRCLE_NOTEBOOK_QUICK", None)
    with tempfile.TemporaryDirectory(prefix="encircle-nb-") as tmp:
        _kernel_spec(Path(tmp) / "spec")
        work = Path(tmp) / "work"
        work.mkdir()
        km = KernelManager(kernel_name=KERNEL,
                           kernel_spec_manager=KernelSpecManager(
                               kernel_dirs=[str(Path(tmp) / "spec" / "kernels")]))
        client = NotebookClient(nb, km=km, timeout=TIMEOUT, store_widget_state=False,
                                resources={"metadata": {"path": str(work)}})
        try:
            client.execute(env=env, cwd=str(work))
        except CellExecutionError as exc:
            last = [ln for ln in str(exc).strip().splitlines() if ln.strip()]
            raise NotebookError(f"notebook {path.name} failed to execute: "
                                f"{last[-1] if last else 'a cell raised'}") from None
        except (CellTimeoutError, DeadKernelError, RuntimeError) as exc:
            raise NotebookError(f"notebook {path.name} failed to execute: "
                                f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None
    nb.metadata.pop("widgets", None)
    return nb


def to_html(nb: Any, title: str) -> str:
    """The executed notebook as a self-contained HTML page (no network resources)."""
    from jinja2 import DictLoader
    from nbconvert import HTMLExporter

    exporter = HTMLExporter(template_name="lab",
                            extra_loaders=[DictLoader({"offline.html.j2": OFFLINE_TEMPLATE})],
                            template_file="offline.html.j2")
    nb.metadata["title"] = title
    body, _ = exporter.from_notebook_node(nb)
    back = ('<p style="font-family: sans-serif; margin: 1rem 2rem;">'
            '<a href="../index.html#6-notebooks">&larr; back to the report</a></p>')
    start = body.index("<body")
    end = body.index(">", start) + 1
    return body[:end] + back + body[end:]


def _outputs(nb: Any) -> tuple[int, int]:
    code = sum(c.cell_type == "code" for c in nb.cells)
    figures = sum("image/png" in o.get("data", {}) for c in nb.cells
                  for o in c.get("outputs", []))
    return code, figures


def _first_heading(nb: Any, default: str) -> str:
    for c in nb.cells:
        if c.cell_type == "markdown":
            for line in c.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip().replace("`", "")
    return default


def build(ctx: Context) -> SectionResult:
    """Execute every notebook and link its HTML page.

    Parameters
    ----------
    ctx
        The report being built; ``--quick`` runs the notebooks in their quick mode.

    Returns
    -------
    Markdown with a table of the pages (cells, figures, seconds).

    Raises
    ------
    NotebookError
        A notebook failed to execute (the build then fails, naming it).
    """
    paths = sorted(notebook_dir().glob("*.py"))
    md = [f"## {TITLE}",
          "Every notebook of `notebooks/` (jupytext percent format, thin over tested code) "
          f"executed headless while the report was built ({'quick' if ctx.quick else 'full'}"
          " mode; the sliders show their initial state, run the notebook in Jupyter to use "
          "them). Open one with `.venv/bin/jupytext --to ipynb notebooks/NAME.py` or "
          "JupyterLab."]
    if not paths:
        md.append(f"> **Not available: notebooks.** No `*.py` file in "
                  f"{code_span(notebook_dir())}.")
        return SectionResult("\n\n".join(md), missing=["notebooks"])
    out = ctx.root / "notebooks"
    out.mkdir(exist_ok=True)
    rows = []
    for path in paths:
        t0 = time.perf_counter()
        nb = execute(path, ctx.quick)
        title = _first_heading(nb, path.stem)
        page = out / f"{path.stem}.html"
        text = to_html(nb, title)
        page.write_text(text, encoding="utf-8")
        cells, figs = _outputs(nb)
        rows.append((f"[{escape_md(path.stem)}]({ctx.rel(page)})", escape_md(title), cells,
                     figs, f"{time.perf_counter() - t0:.1f}"))
    md.append(table(("notebook", "title", "code cells", "figures", "seconds"), rows))
    return SectionResult("\n\n".join(md))
