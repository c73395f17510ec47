"""The HTML page of the report, converted from its Markdown.

Only the Markdown subset the sections write is understood: ``#`` headings, paragraphs,
pipe tables, fenced code blocks, ``- `` lists, ``> `` notes, images on their own line, and
inline code, bold and links. The page is plain HTML with an inline style sheet; figures are
the PNG files next to it.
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
pre { background: #f6f6f8; border: 1px solid #ddd; padding: .6rem; overflow-x: auto;
      font-size: .82rem; line-height: 1.3; }
pre code { background: none; padding: 0; }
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
_INLINE = re.compile(r"`(?P<code>[^`]+)`|\*\*(?P<bold>.+?)\*\*|"
                     r"\[(?P<text>[^\]]+)\]\((?P<href>[^)\s]+)\)")
_HEADING = re.compile(r"^(#{1,6}) (.*)$")


def inline(text: str) -> str:
    """Escape ``text`` and render inline code, bold and links."""
    out, pos = [], 0
    for m in _INLINE.finditer(text):
        out.append(html.escape(text[pos:m.start()]))
        if m.group("code") is not None:
            out.append(f"<code>{html.escape(m.group('code'))}</code>")
        elif m.group("bold") is not None:
            out.append(f"<strong>{inline(m.group('bold'))}</strong>")
        else:
            out.append(f'<a href="{html.escape(m.group("href"))}">'
                       f"{html.escape(m.group('text'))}</a>")
        pos = m.end()
    out.append(html.escape(text[pos:]))
    return "".join(out)


def anchor(title: str) -> str:
    """The ``id`` of a heading (lower case, words joined by ``-``)."""
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")


def _cells(line: str) -> list[str]:
    parts = re.split(r"(?<!\\)\|", line.strip().strip("|"))
    return [p.strip().replace("\\|", "|") for p in parts]


def _table(lines: list[str]) -> str:
    head = _cells(lines[0])
    rows = [_cells(r) for r in lines[2:]]
    out = ["<table>", "<tr>" + "".join(f"<th>{inline(h)}</th>" for h in head) + "</tr>"]
    for row in rows:
        tds = []
        for c in row:
            word = c.strip("*")
            cls = f' class="v-{word}"' if word in _VERDICTS else ""
            tds.append(f"<td{cls}>{inline(c)}</td>")
        out.append("<tr>" + "".join(tds) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def markdown_to_html(md: str) -> str:
    """Convert the report's Markdown subset to an HTML fragment."""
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
        elif m := _HEADING.match(line):
            level, title = len(m.group(1)), m.group(2)
            out.append(f'<h{level} id="{anchor(title)}">{inline(title)}</h{level}>')
            i += 1
        elif m := _IMAGE.match(line.strip()):
            alt, src = m.group("alt"), m.group("src")
            out.append(f'<figure><img src="{html.escape(src)}" alt="{html.escape(alt)}">'
                       f"<figcaption>{inline(alt)}</figcaption></figure>")
            i += 1
        else:
            kind = ("table" if line.startswith("|") else "list" if line.startswith("- ")
                    else "quote" if line.startswith(">") else "para")
            j = i
            while j < len(lines) and lines[j].strip() and not lines[j].startswith("```") \
                    and _kind(lines[j], kind) == kind:
                j += 1
            block = lines[i:j]
            out.append(_block(kind, block))
            i = j
    return "\n".join(out)


def _kind(line: str, current: str) -> str:
    if line.startswith("|"):
        return "table"
    if line.startswith("- "):
        return "list"
    if line.startswith(">"):
        return "quote"
    if _HEADING.match(line) or _IMAGE.match(line.strip()):
        return "other"
    return "list" if current == "list" and line.startswith("  ") else "para"


def _block(kind: str, block: list[str]) -> str:
    if kind == "table":
        return _table(block)
    if kind == "list":
        items: list[str] = []
        for ln in block:
            if ln.startswith("- "):
                items.append(ln[2:])
            else:
                items[-1] += " " + ln.strip()
        return "<ul>\n" + "\n".join(f"<li>{inline(it)}</li>" for it in items) + "\n</ul>"
    if kind == "quote":
        text = " ".join(ln.lstrip(">").strip() for ln in block)
        return f"<blockquote>{inline(text)}</blockquote>"
    return f"<p>{inline(' '.join(ln.strip() for ln in block))}</p>"


def page(title: str, md: str) -> str:
    """A complete HTML document for the Markdown ``md``."""
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
            f"{markdown_to_html(md)}\n</body>\n</html>\n")
