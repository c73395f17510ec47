"""What every report section shares: the build context, the section result, and small
Markdown helpers (tables, code blocks and spans, escaped text, folded ``<details>`` blocks,
the "input missing" note, number formatting)."""

from __future__ import annotations

import hashlib
import html
import json
import math
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class Context:
    """Where and how a report is being built.

    Parameters
    ----------
    root
        The (temporary) report folder being filled; figures go to ``root / "figures"``.
    quick
        Reduced sizes (short simulations, few trials, quick benchmarks).
    full
        Enlarged studies (at least 100 seeds per fault in the campaigns, on Dask).
    seed
        Base seed; every section draws from its own generator derived from it.
    """

    root: Path
    quick: bool = False
    seed: int = 0
    full: bool = False

    def __post_init__(self) -> None:
        if self.quick and self.full:
            raise ValueError("a report is quick or full, not both")

    @property
    def figures(self) -> Path:
        """The figures folder (created on first use)."""
        path = self.root / "figures"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def figure(self, name: str) -> Path:
        """Path of the figure ``name`` (a file name ending in ``.png``)."""
        return self.figures / name

    def rel(self, path: Path) -> str:
        """``path`` relative to the report root, with forward slashes (for links)."""
        return path.relative_to(self.root).as_posix()

    def rng(self, name: str) -> np.random.Generator:
        """A generator for ``name``, reproducible from :attr:`seed` and independent of the
        order in which sections run."""
        digest = hashlib.sha256(name.encode()).digest()
        return np.random.default_rng([self.seed, int.from_bytes(digest[:8], "little")])


@dataclass
class SectionResult:
    """What a section produced.

    Parameters
    ----------
    markdown
        Its Markdown, starting with a ``##`` heading.
    figures
        The figure files it wrote, relative to the report root.
    missing
        Inputs it could not get (it says so in ``markdown`` too).
    errors
        Checks that crashed (shown in the report; the command then exits non-zero).
    math
        The MathML of its ``$...$`` spans (:attr:`analysis.report.mathml.MathSet.spans`).
    """

    markdown: str
    figures: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    math: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Section:
    """One section of the report.

    Parameters
    ----------
    name
        Its name for the progress bar and error messages.
    build
        The module-level function that builds it.
    background
        Run it in a child process beside the others (it must not depend on them).
    exclusive
        Run it after the background sections are done (timings want a quiet machine).
    """

    name: str
    build: Callable[[Context], SectionResult]
    background: bool = False
    exclusive: bool = False


def fmt(value: Any, digits: int = 4) -> str:
    """A number for a table: ``digits`` significant figures, ``-`` for ``None``."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        if not math.isfinite(v):
            return str(v)
        return f"{v:.{digits}g}"
    return str(value)


def cell(text: Any) -> str:
    """Text safe inside a Markdown table cell (one line, pipes escaped)."""
    return " ".join(str(text).split()).replace("|", "\\|")


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown pipe table; cells that are numbers go through :func:`fmt`."""
    lines = ["| " + " | ".join(cell(h) for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    for row in rows:
        lines.append("| " + " | ".join(cell(c if isinstance(c, str) else fmt(c))
                                        for c in row) + " |")
    return "\n".join(lines)


_MARKUP = re.compile(r"([\\`*$\[\]|]|<(?=[A-Za-z/!]))")


def escape_md(text: Any) -> str:
    """Plain text that no Markdown reader (nor :mod:`.html`) turns into markup: backslash,
    backtick, ``*``, ``$``, brackets, pipes and tag-like ``<`` are backslash-escaped."""
    return _MARKUP.sub(r"\\\1", " ".join(str(text).split()))


def code_span(text: Any) -> str:
    """An inline code span of ``text`` (one line), fenced with more backticks than it
    holds, as CommonMark allows."""
    text = " ".join(str(text).split())
    run = max((len(m) for m in re.findall(r"`+", text)), default=0)
    fence = "`" * (run + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def details(summary: str, body: str, anchor_id: str | None = None) -> str:
    """A folded block: ``summary`` is plain text (escaped here), ``body`` is Markdown.
    ``anchor_id`` gives the block an ``id`` to link to."""
    ident = f' id="{anchor_id}"' if anchor_id else ""
    return (f"<details{ident}>\n<summary>{html.escape(' '.join(summary.split()))}</summary>"
            f"\n\n{body}\n\n</details>")


def compact_json(obj: Any) -> str:
    """JSON with one top-level entry per line and each value on one line (valid JSON,
    not one number per line)."""
    if not isinstance(obj, dict) or not obj:
        return json.dumps(obj, default=str)
    body = ",\n".join(f"  {json.dumps(str(k))}: {json.dumps(v, default=str)}"
                       for k, v in obj.items())
    return "{\n" + body + "\n}"


def code_block(obj: Any, lang: str = "json") -> str:
    """A fenced code block; non-strings are shown as :func:`compact_json`."""
    text = obj if isinstance(obj, str) else compact_json(obj)
    return f"```{lang}\n{text.rstrip()}\n```"


def missing_note(what: str, why: str) -> str:
    """The note a section prints when one of its inputs is missing (never skip silently)."""
    return f"> **Not available: {what}.** {why}"


def image(ctx: Context, path: Path, caption: str) -> str:
    """A Markdown image of ``path`` (inside the report) with ``caption`` as alt text."""
    return f"![{cell(caption)}]({ctx.rel(path)})"
