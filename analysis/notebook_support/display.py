"""Quick mode, HTML tables and figures for the notebooks.

Choices: numbers are printed with ``digits`` significant digits (``g`` format, so that
1e-9 errors and 0.06 rad/s read alike); booleans as yes/no; ``None`` as an em dash;
every cell is HTML-escaped (sympy strings such as ``p1**2*r0**2`` arrive intact).
"""

from __future__ import annotations

import base64
import html
import io
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["QUICK_ENV", "cell_text", "figure_png", "html_table", "panel", "quick_mode"]

#: Environment variable that puts every notebook in quick mode (the tests set it).
QUICK_ENV = "ENCIRCLE_NOTEBOOK_QUICK"


def quick_mode() -> bool:
    """True when ``ENCIRCLE_NOTEBOOK_QUICK=1``: short runs, fixed slider values."""
    return os.environ.get(QUICK_ENV) == "1"


def cell_text(value: Any, digits: int = 4) -> str:
    """One table cell as text (module notes)."""
    if value is None:
        return "\u2014"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return f"{value:.{digits}g}"
    return str(value)


def html_table(header: Sequence[str], rows: Iterable[Sequence[Any]], digits: int = 4,
               caption: str | None = None) -> str:
    """An HTML ``<table>`` with escaped cells (for ``IPython.display.HTML``)."""
    out = ['<table class="encircle">']
    if caption:
        out.append(f"<caption>{html.escape(caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header)
               + "</tr></thead><tbody>")
    width = len(header)
    for row in rows:
        cells = list(row)
        if len(cells) != width:
            raise ValueError(f"a row has {len(cells)} cells for {width} columns")
        out.append("<tr>" + "".join(f"<td>{html.escape(cell_text(c, digits))}</td>"
                                    for c in cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def figure_png(fig: Any, dpi: int = 100) -> bytes:
    """The PNG bytes of a matplotlib figure, which is then closed (works with any backend,
    the headless ``Agg`` one included)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def panel(*parts: str | bytes | Path) -> str:
    """One HTML block from parts: HTML strings as they are, PNG bytes and PNG files as
    inline ``<img>`` (base64), so that a live notebook can replace its whole output in
    place (``display(..., display_id=True)`` and ``handle.update``) and a headless run
    keeps its figures without a widget state."""
    out = []
    for part in parts:
        if isinstance(part, Path):
            part = part.read_bytes()
        if isinstance(part, bytes):
            if part[:8] != b"\x89PNG\r\n\x1a\n":
                raise ValueError("panel takes PNG images only")
            data = base64.b64encode(part).decode("ascii")
            out.append(f'<img src="data:image/png;base64,{data}" style="max-width:100%"/>')
        else:
            out.append(part)
    return "<div>\n" + "\n".join(out) + "\n</div>"
