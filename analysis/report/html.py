"""The HTML page of the report, converted from its Markdown.

Only the Markdown subset the sections write is understood: ``#`` headings, paragraphs,
pipe tables, fenced code blocks, ``- `` lists, ``> `` notes, images on their own line,
``<details>``/``<summary>`` lines (folded blocks, passed through as written), ``$$...$$``
display math on its own line, and inline code (any number of backticks, as in CommonMark),
``$...$`` math, bold, italics, links and backslash escapes. Math spans become the MathML
their section recorded (:class:`analysis.report.mathml.MathSet`); a span without MathML is
an error. The page is plain HTML with an inline style sheet; figures are the PNG files next
to it. Wide tables and code scroll inside their box, never the page.
"""

from __future__ import annotations

import html
import re

STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 72rem;
       margin: 2rem auto; padding: 0 1.2rem; line-height: 1.45; color: #1d1d1f; }
h1 { border-bottom: 2px solid #444; padding-bottom: .3rem; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .2rem; margin-top: 2.4rem; }
table { border-collapse: collapse; margin: .8rem 0; font-size: .9rem; }
th, td { border: 1px solid #ccc; padding: .25rem .55rem; text-align: left;
         vertical-align: top; }
th { background: #f0f0f3; }
tr:nth-child(even) td { background: #fafafa; }
code { background: #f3f3f6; padding: 0 .2rem; border-radius: 3px; font-size: .88em; }
table { display: block; max-width: 100%; overflow-x: auto; }
td, th { overflow-wrap: break-word; }
td { max-width: 40rem; }
td[class^="v-"] { white-space: nowrap; }
code { overflow-wrap: break-word; }
pre { background: #f6f6f8; border: 1px solid #ddd; padding: .6rem; overflow: auto;
      max-height: 28rem; max-width: 100%; font-size: .82rem; line-height: 1.3; }
pre code { background: none; padding: 0; overflow-wrap: normal; }
details { border: 1px solid #ddd; border-radius: 4px; margin: .5rem 0; padding: .2rem .7rem; }
details[open] { padding-bottom: .5rem; }
summary { cursor: pointer; font-weight: 600; overflow-wrap: anywhere; }
math { font-size: 1.05em; }
math[display="block"] { margin: .6rem 0; overflow-x: auto; max-width: 100%; }
td math { overflow-x: auto; max-width: 100%; }
blockquote { border-left: 4px solid #d9822b; background: #fff7ee; margin: .8rem 0;
             padding: .4rem .9rem; }
figure { margin: 1rem 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .85rem; color: #555; }
td.v-refuted, td.v-conditional { font-weight: bold; }
td.v-refuted { color: #b00020; }
td.v-conditional { color: #a05a00; }
td.v-proved { color: #1b6e20; }
td.v-confirmed { color: #2a5db0; }
"""

_VERDICTS = ("proved", "confirmed", "conditional", "refuted", "open", "CRASHED")
_IMAGE = re.compile(r"^!\[(?P<alt>[^\]]*)\]\((?P<src>[^)\s]+)\)$")
_INLINE = re.compile(r"\\(?P<esc>[!-/:-@\[-`{-~])|"
                     r"(?<!`)(?P<ticks>`+)(?!`)(?P<code>.+?)(?<!`)(?P=ticks)(?!`)|"
                     r"\$(?P<math>[^$\s](?:[^$]*[^$\s])?)\$|"
                     r"(?<![\w*])\*\*(?P<bold>[^\s*](?:.*?[^\s*])??)\*\*(?![\w*])|"
                     r"(?<![\w*])\*(?P<em>[^\s*](?:[^*]*?[^\s*])??)\*(?![\w*])|"
                     r"\[(?P<text>[^\]]+)\]\((?P<href>[^)\s]+)\)")
_HEADING = re.compile(r"^(#{1,6}) (.*)$")
_DISPLAY = re.compile(r"^\$\$(?P<math>.+)\$\$$")
_DETAILS = re.compile(r'^(<details( id="[a-z0-9-]+")?>|<summary>[^<>]*</summary>|</details>)$')


class MathError(ValueError):
    """A math span has no MathML (its section did not record it)."""


def _math(latex: str, math: dict[str, str]) -> str:
    key = " ".join(latex.split())
    if key not in math:
        raise MathError(f"no MathML recorded for the math span ${latex}$")
    return math[key]


def inline(text: str, math: dict[str, str] | None = None) -> str:
    """Escape ``text`` and render inline code, math, bold and links."""
    math = {} if math is None else math
    out, pos = [], 0
    for m in _INLINE.finditer(text):
        out.append(html.escape(text[pos:m.start()]))
        if m.group("esc") is not None:
            out.append(html.escape(m.group("esc")))
        elif m.group("code") is not None:
            code = m.group("code")
            if code.startswith(" ") and code.endswith(" ") and code.strip():
                code = code[1:-1]  # CommonMark strips one space each side
            out.append(f"<code>{html.escape(code)}</code>")
        elif m.group("math") is not None:
            out.append(_math(m.group("math"), math))
        elif m.group("bold") is not None:
            out.append(f"<strong>{inline(m.group('bold'), math)}</strong>")
        elif m.group("em") is not None:
            out.append(f"<em>{inline(m.group('em'), math)}</em>")
        else:
            out.append(f'<a href="{html.escape(m.group("href"))}">'
                       f"{inline(m.group('text'), math)}</a>")
        pos = m.end()
    out.append(html.escape(text[pos:]))
    return "".join(out)


def anchor(title: str) -> str:
    """The ``id`` of a heading (lower case, words joined by ``-``)."""
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")


def _cells(line: str) -> list[str]:
    parts = re.split(r"(?<!\\)\|", line.strip().strip("|"))
    return [p.strip().replace("\\|", "|") for p in parts]


def _table(lines: list[str], math: dict[str, str]) -> str:
    head = _cells(lines[0])
    rows = [_cells(r) for r in lines[2:]]
    out = ["<table>", "<tr>" + "".join(f"<th>{inline(h, math)}</th>" for h in head) + "</tr>"]
    for row in rows:
        tds = []
        for c in row:
            word = c.strip("*")
            cls = f' class="v-{word}"' if word in _VERDICTS else ""
            tds.append(f"<td{cls}>{inline(c, math)}</td>")
        out.append("<tr>" + "".join(tds) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def markdown_to_html(md: str, math: dict[str, str] | None = None) -> str:
    """Convert the report's Markdown subset to an HTML fragment.

    Parameters
    ----------
    md
        The Markdown.
    math
        LaTeX of each math span -> its MathML (:attr:`analysis.report.mathml.MathSet.spans`).

    Raises
    ------
    MathError
        A math span is not in ``math``.
    """
    math = {} if math is None else math
    lines = md.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
        elif line.startswith("```"):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            out.append("<pre><code>" + html.escape("\n".join(lines[i + 1:j])) + "</code></pre>")
            i = j + 1
        elif _DETAILS.match(line.strip()):
            out.append(line.strip())
            i += 1
        elif m := _DISPLAY.match(line.strip()):
            out.append(_math(m.group("math"), math).replace("<math ", '<math display="block" ', 1))
            i += 1
        elif m := _HEADING.match(line):
            level, title = len(m.group(1)), m.group(2)
            out.append(f'<h{level} id="{anchor(title)}">{inline(title, math)}</h{level}>')
            i += 1
        elif m := _IMAGE.match(line.strip()):
            alt, src = m.group("alt"), m.group("src")
            out.append(f'<figure><img src="{html.escape(src)}" alt="{html.escape(alt)}">'
                       f"<figcaption>{inline(alt, math)}</figcaption></figure>")
            i += 1
        else:
            kind = ("table" if line.startswith("|") else "list" if line.startswith("- ")
                    else "quote" if line.startswith(">") else "para")
            j = i
            while j < len(lines) and lines[j].strip() and not lines[j].startswith("```") \
                    and _kind(lines[j], kind) == kind:
                j += 1
            block = lines[i:j]
            out.append(_block(kind, block, math))
            i = j
    return "\n".join(out)


def _kind(line: str, current: str) -> str:
    if line.startswith("|"):
        return "table"
    if line.startswith("- "):
        return "list"
    if line.startswith(">"):
        return "quote"
    if _HEADING.match(line) or _IMAGE.match(line.strip()) or _DETAILS.match(line.strip()) \
            or _DISPLAY.match(line.strip()):
        return "other"
    return "list" if current == "list" and line.startswith("  ") else "para"


def _block(kind: str, block: list[str], math: dict[str, str]) -> str:
    if kind == "table":
        return _table(block, math)
    if kind == "list":
        items: list[str] = []
        for ln in block:
            if ln.startswith("- "):
                items.append(ln[2:])
            else:
                items[-1] += " " + ln.strip()
        return "<ul>\n" + "\n".join(f"<li>{inline(it, math)}</li>" for it in items) + "\n</ul>"
    if kind == "quote":
        text = " ".join(ln.lstrip(">").strip() for ln in block)
        return f"<blockquote>{inline(text, math)}</blockquote>"
    return f"<p>{inline(' '.join(ln.strip() for ln in block), math)}</p>"


def page(title: str, md: str, math: dict[str, str] | None = None) -> str:
    """A complete HTML document for the Markdown ``md`` (``math`` as in
    :func:`markdown_to_html`)."""
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
            f"{markdown_to_html(md, math)}\n</body>\n</html>\n")
