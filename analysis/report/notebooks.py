"""Section 6: every notebook of ``notebooks/`` (jupytext percent ``.py`` files), executed
headless and written as an HTML page under ``notebooks/`` of the report.

Pipeline: jupytext reads the ``.py`` file, nbclient executes it in a fresh kernel,
nbconvert's ``HTMLExporter`` writes the page.

Choices:

* The kernel is this very interpreter (a kernel spec written to a temporary folder), so the
  pages show the code of this checkout whatever kernels the user has installed. Each
  kernel is shut down as soon as its notebook has run or failed.
* The kernel's working directory is a temporary folder, deleted afterwards; its environment
  is ours plus ``MPLBACKEND=Agg`` and, for ``encircle report --quick``,
  ``ENCIRCLE_NOTEBOOK_QUICK=1`` (the notebooks' documented quick mode).
* The pages must read offline: the lab template is used without its remote scripts
  (require.js, MathJax, mermaid and the widget renderer from a CDN) and without the saved
  widget state; figures are embedded in the page as PNG.
* Mathematics needs no network either: LaTeX outputs (``IPython.display.Math``, sympy's
  ``text/latex``) and ``$...$``/``$$...$$`` spans of Markdown cells are converted to MathML
  with latex2mathml (the LaTeX is the notebooks' own, not sympy expressions, so sympy's
  MathML printer cannot be used). A formula the converter refuses stays LaTeX and the
  section's table counts it.
* Widgets are drawn statically, as they stand after the run: an output widget becomes
  its outputs (figures, tables), a container its children, a control one line with its
  description and value (the page cannot run the widget manager offline).
* A notebook that fails to execute fails the whole build, with one line naming it: a
  report that silently lacks a page is worse than no new report.
"""

from __future__ import annotations

import json
import os
import re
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


_MD_MATH = re.compile(r"(?<![\\$])\$\$(?P<block>.+?)\$\$|(?<![\\$])\$(?P<inline>[^$\n]+?)\$",
                      re.S)
_CODE = re.compile(r"(```.*?```|`[^`\n]*`)", re.S)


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
    from nbclient.exceptions import CellExecutionError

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
        # store_widget_state stays on: without it nbclient 0.11 fails on output widgets
        # (KeyError in output_widget.py); the state is dropped below instead.
        client = NotebookClient(nb, km=km, timeout=TIMEOUT,
                                resources={"metadata": {"path": str(work)}})
        try:
            # cleanup_kc: a client given its kernel manager leaves the kernel running
            # otherwise (until this process exits), one idle kernel per notebook
            client.execute(env=env, cwd=str(work), cleanup_kc=True)
        except CellExecutionError as exc:
            plain = re.sub(r"\x1b\[[0-9;]*[A-Za-z]", "", str(exc))  # ANSI colours
            last = [ln for ln in plain.strip().splitlines() if ln.strip()]
            raise NotebookError(f"notebook {path.name} failed to execute: "
                                f"{last[-1] if last else 'a cell raised'}") from None
        except Exception as exc:  # noqa: BLE001 - timeouts, a dead kernel, nbclient errors
            # whatever stopped it, the build fails with one line naming the notebook
            raise NotebookError(f"notebook {path.name} failed to execute: "
                                f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None
    flatten_widgets(nb)
    return nb


_WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
_WIDGET_STATE = "application/vnd.jupyter.widget-state+json"


def flatten_widgets(nb: Any) -> int:
    """Replace every widget output by what the widget shows (module docstring) and drop
    the saved widget state; returns how many widget outputs were replaced."""
    import nbformat

    state = nb.metadata.get("widgets", {}).get(_WIDGET_STATE, {}).get("state", {})

    def shown(model_id: str, depth: int = 0) -> list[Any]:
        model = state.get(model_id)
        if model is None or depth > 20:
            return []
        st = model.get("state", {})
        if model.get("model_name") == "OutputModel":
            return [nbformat.from_dict(o) for o in st.get("outputs", [])]
        if "children" in st:
            return [o for c in st["children"] for o in shown(str(c).removeprefix("IPY_MODEL_"),
                                                             depth + 1)]
        if "value" in st and st.get("description"):
            text = f"{st['description']} {st['value']}"
            return [nbformat.v4.new_output("display_data", data={"text/plain": text})]
        return []

    replaced = 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        outs = []
        for out in cell.get("outputs", []):
            view = out.get("data", {}).get(_WIDGET_VIEW)
            if view is None:
                outs.append(out)
            else:
                outs += shown(view.get("model_id", ""))
                replaced += 1
        cell.outputs = outs
    nb.metadata.pop("widgets", None)
    return replaced


def latex_to_mathml(latex: str, display: bool) -> str | None:
    """MathML for ``latex`` (without its ``$`` delimiters), ``None`` if the converter
    refuses it."""
    from latex2mathml.converter import convert

    try:
        return convert(latex.strip(), display="block" if display else "inline")
    except Exception:  # noqa: BLE001 - any refusal leaves the LaTeX, counted by the caller
        return None


def mathml_notebook(nb: Any) -> tuple[int, int]:
    """Add MathML to the notebook in place: a ``text/html`` beside each ``text/latex``
    output, and ``<math>`` for the math spans of Markdown cells (outside code). Returns
    ``(converted, refused)``."""
    done = refused = 0

    def span(m: re.Match[str]) -> str:
        nonlocal done, refused
        block = m.group("block")
        got = latex_to_mathml(block if block is not None else m.group("inline"),
                              block is not None)
        if got is None:
            refused += 1
            return m.group(0)
        done += 1
        return got

    for cell in nb.cells:
        if cell.cell_type == "markdown":
            parts = _CODE.split(cell.source)
            cell.source = "".join(p if i % 2 else _MD_MATH.sub(span, p)
                                  for i, p in enumerate(parts))
            continue
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if "text/latex" in data and "text/html" not in data:
                tex = data["text/latex"]
                tex = tex if isinstance(tex, str) else "".join(tex)
                body = tex.strip().strip("$").replace(r"\displaystyle", "", 1)
                got = latex_to_mathml(body, True)
                if got is None:
                    refused += 1
                else:
                    data["text/html"] = got
                    done += 1
    return done, refused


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
        formulas, refused = mathml_notebook(nb)
        text = to_html(nb, title)
        page.write_text(text, encoding="utf-8")
        cells, figs = _outputs(nb)
        rows.append((f"[{escape_md(path.stem)}]({ctx.rel(page)})", escape_md(title), cells,
                     figs, formulas, refused, f"{time.perf_counter() - t0:.1f}"))
    md.append(table(("notebook", "title", "code cells", "figures", "formulas (MathML)",
                     "formulas left as LaTeX", "seconds"), rows))
    return SectionResult("\n\n".join(md))
