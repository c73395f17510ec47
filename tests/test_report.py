"""The report builder (``encircle report``): a full quick build, its claims, figures and
HTML; the atomic swap (a failed build keeps the previous report, a good one replaces it);
refusal to replace a folder that is not a report; the Markdown-to-HTML subset."""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from analysis.cli import main
from analysis.report import build as report_build
from analysis.report.base import Context, Section, SectionResult
from analysis.report.html import markdown_to_html

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def built(quick_report) -> Path:
    """The session's one quick build of the whole report through the command line
    (tests/conftest.py); tests copy it before changing anything."""
    return quick_report.out


def test_report_files_exist(built: Path) -> None:
    for name in ("index.md", "index.html", "claims.json"):
        assert (built / name).is_file() and (built / name).stat().st_size > 0
    assert not list(built.parent.glob(".reports.*")), "temporary folders left behind"


def test_every_claim_id_is_in_markdown_and_html(built: Path) -> None:
    claims = json.loads((built / "claims.json").read_text())["claims"]
    assert len(claims) >= 21
    md, page = (built / "index.md").read_text(), (built / "index.html").read_text()
    for rec in claims:
        assert f"`{rec['id']}`" in md, rec["id"]
        assert f"<code>{rec['id']}</code>" in page, rec["id"]
    # refuted claims are listed where the report says the paper is wrong
    wrong = md.split("### Where the paper is wrong")[1].split("### All claims")[0]
    for rec in claims:
        if rec["verdict"] == "refuted":
            assert rec["id"] in wrong
        if rec["verdict"] in ("refuted", "conditional"):
            assert f"### `{rec['id']}`" in md  # detail with counterexample


def test_every_section_is_present(built: Path) -> None:
    md = (built / "index.md").read_text()
    for mod in ("claims", "paper_figures", "sensing", "spectra", "lyapunov", "design",
                "campaigns", "notebooks", "bench"):
        title = getattr(report_build, mod).TITLE
        assert f"## {title}" in md
    assert "quick mode" in md


def _referenced(built: Path) -> tuple[set[str], set[str]]:
    md = set(re.findall(r"!\[[^\]]*\]\(([^)]+)\)", (built / "index.md").read_text()))
    page = set(re.findall(r'<img src="([^"]+)"', (built / "index.html").read_text()))
    return md, page


def test_figures_referenced_exist_as_valid_pngs(built: Path) -> None:
    md, page = _referenced(built)
    assert md == page
    assert len(md) >= 15  # the report shows at least 15 figures
    on_disk = {p.relative_to(built).as_posix() for p in (built / "figures").glob("*.png")}
    assert on_disk == md, "figures written but not shown, or shown but not written"
    for rel in md:
        path = built / rel
        assert path.parent == built / "figures"
        assert path.read_bytes()[:8] == PNG_MAGIC, rel
        img = imread(path)
        assert img.ndim == 3 and min(img.shape[:2]) > 200, rel
        assert float(np.std(img[..., :3])) > 0.01, f"{rel} is blank"


def test_fig5_table_quotes_paper_values(built: Path) -> None:
    md = (built / "index.md").read_text()
    R = 0.5
    for n in (3, 4):  # the windows of a quick (300 s) paper-fig4 run
        assert f"| {n} | consecutive distance [m] | 2R sin(pi/n) | " \
               f"{2 * R * np.sin(np.pi / n):.4g} |" in md
    assert "| Omega | 0.06 |" in md


def _cheap(ctx: Context) -> SectionResult:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    path = ctx.figure("cheap.png")
    fig.savefig(path)
    plt.close(fig)
    return SectionResult(f"## Cheap\n\n![a line]({ctx.rel(path)})", figures=[ctx.rel(path)])


def _boom(ctx: Context) -> SectionResult:
    raise RuntimeError("this section\nfails on purpose")


def _snapshot(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_failed_build_keeps_previous_report(built: Path, tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "reports"
    shutil.copytree(built, out)
    before = _snapshot(out)
    monkeypatch.setattr(report_build, "SECTIONS",
                        (Section("cheap", _cheap), Section("boom", _boom)))
    capsys.readouterr()
    assert main(["report", "--out", str(out), "--quick", "--no-progress"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "'boom'" in err and "RuntimeError" in err and "on purpose" in err
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reports"]  # no temporaries


def test_good_build_replaces_previous_report(built: Path, tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "reports"
    shutil.copytree(built, out)
    monkeypatch.setattr(report_build, "SECTIONS", (Section("cheap", _cheap),))
    assert main(["report", "--out", str(out), "--no-progress"]) == 0
    assert "## Cheap" in (out / "index.md").read_text()
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["cheap.png"]
    assert not (out / "claims.json").exists()  # the whole folder was replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reports"]


def test_refuses_to_replace_a_folder_that_is_not_a_report(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "src.py").write_text("print('mine')\n")
    assert main(["report", "--out", str(tmp_path), "--quick", "--no-progress"]) == 2
    assert "refusing" in capsys.readouterr().err
    assert (tmp_path / "src.py").read_text() == "print('mine')\n"
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["report", "--out", str(afile), "--no-progress"]) == 2
    assert afile.read_text() == "x"


def test_markdown_subset_to_html() -> None:
    md = ("## A & B\n\nText with `x<y` and **bold** and [link](claims.json).\n\n"
          "| id | verdict |\n|---|---|\n| `a\\|b` | refuted |\n\n"
          "```json\n{\"k\": \"<v>\"}\n```\n\n- one\n- two\n\n> **Not available: x.** why\n\n"
          "![caption](figures/f.png)")
    out = markdown_to_html(md)
    assert '<h2 id="a-b">A &amp; B</h2>' in out
    assert "<code>x&lt;y</code>" in out and "<strong>bold</strong>" in out
    assert '<a href="claims.json">link</a>' in out
    assert '<td><code>a|b</code></td><td class="v-refuted">refuted</td>' in out
    assert "<pre><code>{&quot;k&quot;: &quot;&lt;v&gt;&quot;}</code></pre>" in out
    assert "<ul>\n<li>one</li>\n<li>two</li>\n</ul>" in out
    assert "<blockquote><strong>Not available: x.</strong> why</blockquote>" in out
    assert '<img src="figures/f.png" alt="caption">' in out


def test_lyapunov_section_says_when_its_api_is_missing(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    from analysis.report import lyapunov

    monkeypatch.setitem(sys.modules, "proofs.lyapunov", None)  # import now fails
    res = lyapunov.build(Context(root=tmp_path, quick=True))
    assert res.missing == ["lyapunov"] and res.figures == []
    assert "Not available: Lyapunov certificates" in res.markdown


def test_bench_section_reports_a_failing_group(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    from types import SimpleNamespace

    import analysis.bench
    from analysis.report import bench

    def broken(quick: bool) -> list[dict]:
        raise ValueError("no baseline")

    def fine(quick: bool) -> list[dict]:
        return [{"name": "x-rate", "value": 2.0, "unit": "ops/s", "baseline": 1.0,
                 "ratio": 2.0}]

    monkeypatch.setattr(analysis.bench, "available", lambda: {
        "broken": SimpleNamespace(run=broken, __doc__="Broken."),
        "fine": SimpleNamespace(run=fine, __doc__="Fine.")})
    res = bench.build(Context(root=tmp_path, quick=True))
    assert res.missing == ["broken"]
    assert "Not available: benchmark `broken`" in res.markdown and "no baseline" in res.markdown
    assert "| `x-rate` | 2 | ops/s | 1 | 2x |" in res.markdown


# ------------------------------------------------------------------------- a readable report
def _outside(page: str, *tags: str) -> str:
    """``page`` with the elements ``tags`` (and their content) removed."""
    for tag in tags:
        page = re.sub(rf"<{tag}[\s>].*?</{tag}>", " ", page, flags=re.S)
    return page


def _claims(built: Path) -> list[dict]:
    return json.loads((built / "claims.json").read_text())["claims"]


def test_sympy_expressions_are_mathml(built: Path) -> None:
    from analysis.report.mathml import parse_sympy, to_mathml

    page, md = (built / "index.html").read_text(), (built / "index.md").read_text()
    assert page.count('<math xmlns="http://www.w3.org/1998/Math/MathML"') >= 30
    assert 'display="block"' in page  # the spectra section's equations
    flat = next(r for r in _claims(built) if r["id"] == "flatness")
    for key in ("omega_denominator",):
        expr = parse_sympy(flat["evidence"][key])
        assert to_mathml(expr) in page
        assert "$p_{1}^{2} r_{0}^{2} + r_{1}^{2}$" in md
    assert "$" not in _outside(page, "math", "pre", "code", "style")  # no raw LaTeX left


def test_sympy_strings_are_not_mangled_by_markdown(built: Path) -> None:
    page, md = (built / "index.html").read_text(), (built / "index.md").read_text()
    text = _outside(page, "math", "pre", "code", "style", "summary")  # summary: plain text
    assert "*" not in re.sub(r"<[^>]+>", "", text)  # no asterisk left as text
    assert not re.search(r"\w<(strong|em)>", page), "intraword emphasis"
    # code blocks and spans, math, escapes and <summary> lines (raw HTML: Markdown leaves
    # them alone)
    plain = re.sub(r"^```.*?^```", " ", md, flags=re.S | re.M)
    plain = re.sub(r"(`+).+?\1|\$[^$]+\$|\\.|<summary>.*</summary>", " ", plain)
    assert not re.search(r"\w\*+\w", plain), "intraword asterisks in the Markdown"
    assert "p1**2*r0**2" not in text


def test_no_literal_backticks_in_html(built: Path) -> None:
    text = re.sub(r"<[^>]+>", "", _outside((built / "index.html").read_text(), "pre"))
    assert "`" not in text


def test_evidence_is_folded_and_claims_table_leads(built: Path) -> None:
    page = (built / "index.html").read_text()
    assert "<th>id</th><th>verdict</th><th>statement</th><th>condition</th>" in page
    # every <pre> is inside a <details>; none before the first figure outside one
    assert "<pre>" not in _outside(page, "details")
    for rec in _claims(built):
        assert f'<details id="evidence-{rec["id"]}">' in page, rec["id"]
    # before the first figure: the claims section, its evidence folded (unfolded, it was
    # 20,000 px of one-number-per-line JSON)
    head = page.split("<figure>")[0]
    visible = re.sub(r"<[^>]+>", "", _outside(head, "details", "style"))
    # a row of the claims table is about 300-400 visible characters; unfolded evidence
    # would add thousands per claim
    assert len(visible) < 450 * len(_claims(built)), len(visible)


def test_ordering_counterexamples_have_phase_figures(built: Path) -> None:
    from analysis.report.ordering_figures import ordering_cases

    md = (built / "index.md").read_text()
    shown = 0
    for rec in _claims(built):
        for where, _ in ordering_cases(rec):
            name = f"ordering-{rec['id']}" + ("" if where == "counterexample" else f"-{where}")
            assert f"(figures/{name}.png)" in md, name
            shown += 1
    assert shown >= 3  # order-v2, order-v3, reference-collision-free
    assert "crossing not reproduced" not in md


def test_notebook_pages_are_linked_and_offline(built: Path) -> None:
    from analysis.report.notebooks import notebook_dir

    page = (built / "index.html").read_text()
    stems = [p.stem for p in sorted(notebook_dir().glob("*.py"))]
    assert stems
    for stem in stems:
        nb = built / "notebooks" / f"{stem}.html"
        assert f'href="notebooks/{stem}.html"' in page, stem
        html = nb.read_text()
        assert "data:image/png;base64," in html, f"{stem}: no figure"
        assert not re.search(r"<(script|link)[^>]+(src|href)=\"https?:", html), stem


@pytest.mark.slow
def test_failing_notebook_fails_the_build_naming_it(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    from analysis.report import notebooks

    folder = tmp_path / "nbs"
    folder.mkdir()
    (folder / "ok.py").write_text("# %%\nprint('fine')\n")
    (folder / "broken.py").write_text("# %%\nraise ValueError('on purpose')\n")
    monkeypatch.setattr(notebooks, "notebook_dir", lambda: folder)
    monkeypatch.setattr(report_build, "SECTIONS", (Section("notebooks", notebooks.build),))
    out = tmp_path / "reports"
    assert main(["report", "--out", str(out), "--quick", "--no-progress"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "broken.py" in err and "on purpose" in err
    assert not out.exists()


@pytest.mark.slow
def test_each_notebook_kernel_is_shut_down_once_it_ran_or_failed(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from jupyter_client import manager

    from analysis.report import notebooks

    started: list = []

    class Recorded(manager.KernelManager):
        def __init__(self, *args, **keywords) -> None:
            super().__init__(*args, **keywords)
            started.append(self)

    monkeypatch.setattr(manager, "KernelManager", Recorded)
    (tmp_path / "ok.py").write_text("# %%\nprint('fine')\n")
    (tmp_path / "broken.py").write_text("# %%\nraise ValueError('on purpose')\n")
    notebooks.execute(tmp_path / "ok.py", quick=True)
    with pytest.raises(notebooks.NotebookError, match="on purpose"):
        notebooks.execute(tmp_path / "broken.py", quick=True)
    assert len(started) == 2
    assert not any(km.has_kernel for km in started), "a kernel is still running"


def test_parse_sympy_takes_expressions_not_prose() -> None:
    import sympy as sp

    from analysis.report.mathml import parse_sympy

    g, rho = sp.symbols("gamma rho")
    assert parse_sympy("-omega + v*sin(gamma)/rho") == -sp.Symbol("omega") + \
        sp.Symbol("v") * sp.sin(g) / rho  # gamma is a symbol, not the Gamma function
    assert parse_sympy("[[1, x], [y, 2]]").shape == (2, 2)
    assert parse_sympy("c*sigma^2") == sp.Symbol("c") * sp.Symbol("sigma") ** 2
    for text in ("xi = 0 (Cartesian det = xi)", "none", "K_phi (1 - cos(2 pi/n))",
                 "__import__('os')", "x.real", "phi(t)"):
        assert parse_sympy(text) is None, text


def test_math_span_without_mathml_is_an_error() -> None:
    from analysis.report.html import MathError
    from analysis.report.mathml import MathSet

    m = MathSet()
    md = f"Rate {m.md('K_phi*(1 - cos(2*pi/n))')}."
    assert "<math" in markdown_to_html(md, m.spans)
    with pytest.raises(MathError, match="no MathML"):
        markdown_to_html(md, {})


def test_markdown_escapes_code_spans_and_details() -> None:
    from analysis.report.base import code_span, details, escape_md

    out = markdown_to_html(escape_md("p1**2*r0**2 and $x$ and `y` and [a](b)"))
    assert out == "<p>p1**2*r0**2 and $x$ and `y` and [a](b)</p>"
    assert markdown_to_html("``x`y`` and ``q``") == "<p><code>x`y</code> and <code>q</code></p>"
    assert markdown_to_html(code_span("a`b")) == "<p><code>a`b</code></p>"
    assert markdown_to_html("*it* a*b*c **b**") == \
        "<p><em>it</em> a*b*c <strong>b</strong></p>"
    assert markdown_to_html("**0**, x **1 cm**") == \
        "<p><strong>0</strong>, x <strong>1 cm</strong></p>"
    folded = markdown_to_html(details("Evidence <x>", "| k | v |\n|---|---|\n| a | 1 |", "ev"))
    assert folded.startswith('<details id="ev">\n<summary>Evidence &lt;x&gt;</summary>\n<table>')
    assert folded.endswith("</details>")


@pytest.mark.slow
def test_spectrum_check_flags_a_wrong_closed_form(tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    from analysis.report import spectra
    from proofs.lyapunov.ring import Gains

    ctx = Context(root=tmp_path, quick=True)
    _, worst = spectra.eigen_figure(ctx, 2, Gains())
    assert worst <= spectra.EIG_TOL
    real = spectra.closed_form_eigs
    monkeypatch.setattr(spectra, "closed_form_eigs", lambda v, n, g: real(v, n, g) + 1e-3j)
    _, worst = spectra.eigen_figure(ctx, 2, Gains())
    assert worst > spectra.EIG_TOL


def test_crossing_agreement() -> None:
    from analysis.report.ordering_figures import crossing_agrees

    assert crossing_agrees(0.5, 0.5 * (1 + 1e-9)) and crossing_agrees(None, None)
    assert not crossing_agrees(0.5, 0.51) and not crossing_agrees(0.5, None)


# ------------------------------------------------------------------ a real browser (Chromium)
def _chromium() -> str | None:
    from analysis.report.browser_check import find_chromium

    return find_chromium()


# On a developer's machine without Chromium these two skip (and say so); in CI (.ci/run
# installs Chromium first) a missing browser is a failure, not a skip.
needs_chromium = pytest.mark.skipif(_chromium() is None and not os.environ.get("CI"),
                                    reason="Chromium is not installed (apt-get install "
                                    "chromium; .ci/run installs it)")


@needs_chromium
def test_built_report_passes_the_browser_check(built: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    from analysis.report.browser_check import main as check

    assert check([str(built)]) == 0, capsys.readouterr().out
    out = capsys.readouterr().out
    assert "index.html:" in out and "notebooks/" in out and "0 with problems" in out


@pytest.mark.slow
@needs_chromium
def test_browser_check_catches_broken_pages(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    from analysis.report.browser_check import main as check

    (tmp_path / "index.html").write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"></head><body>'
        '<img src="figures/missing.png" alt="x"><a href="nowhere.html">a</a>'
        '<a href="#no-such-anchor">b</a><a href="page.html">c</a>'
        '<script>console.error("boom")</script>'
        '<div style="width: 3000px">wide</div>'
        "<p><mfrac><mi>a</mi><mi>b</mi></mfrac></p>"  # MathML outside <math>: not laid out
        "</body></html>")
    (tmp_path / "page.html").write_text(
        '<!DOCTYPE html><html><head><script src="https://example.invalid/x.js"></script>'
        "</head><body>p</body></html>")
    assert check([str(tmp_path)]) == 1
    out = capsys.readouterr().out
    for what in ("broken image: figures/missing.png", "broken link:", "nowhere.html",
                 "missing anchor", "console error", "boom", "wider than the window",
                 "MathML not laid out", "page.html: requests a remote resource"):
        assert what in out, what
    (tmp_path / "index.html").write_text("<!DOCTYPE html><html><body><p id='a'>fine</p>"
                                         "<a href='#a'>a</a></body></html>")
    assert check([str(tmp_path)]) == 0
    assert check([str(tmp_path / "none")]) == 2


def test_readme_shows_the_report_and_a_generated_picture() -> None:
    from analysis.report.readme_figure import main as figure_main

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    assert "](docs/paper-fig4-trajectories.png)" in readme
    png = root / "docs" / "paper-fig4-trajectories.png"
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size < 200_000
    assert "encircle report --quick" in readme and "make report-check" in readme
    proofs = readme.split("## The proof checks")[1].split("\n## ")[0]
    named = set(re.findall(r"(test_\w+\.py)", proofs))
    assert len(named) >= 10
    for name in named:
        assert (root / "tests" / name).is_file(), name
    assert figure_main([]) == 2 and figure_main(["picture.jpg"]) == 2


def test_widgets_are_drawn_statically() -> None:
    import nbformat

    from analysis.report.notebooks import flatten_widgets

    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell("ui")
    view = "application/vnd.jupyter.widget-view+json"
    cell.outputs = [nbformat.v4.new_output("display_data", data={
        view: {"model_id": "box", "version_major": 2, "version_minor": 0},
        "text/plain": "VBox(...)"}), nbformat.v4.new_output("stream", text="kept\n")]
    nb.cells = [cell]
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {
        "box": {"model_name": "VBoxModel", "state": {"children": ["IPY_MODEL_k", "IPY_MODEL_o"]}},
        "k": {"model_name": "FloatSliderModel", "state": {"description": "K_phi", "value": 0.1}},
        "o": {"model_name": "OutputModel", "state": {"outputs": [
            {"output_type": "stream", "name": "stdout", "text": "table\n"}]}}}}}
    assert flatten_widgets(nb) == 1
    outs = nb.cells[0].outputs
    assert [o.get("data", {}).get("text/plain") or o.get("text") for o in outs] == \
        ["K_phi 0.1", "table\n", "kept\n"]
    assert "widgets" not in nb.metadata


def test_design_section_shows_both_gain_sets(built: Path) -> None:
    md = (built / "index.md").read_text()
    section = md.split("## Gain design", 1)[1].split("\n## ", 1)[0]
    assert "Solve_Succeeded" in section
    for label in ("| hand-picked | ideal |", "| designed | ideal |", "| designed | laser |"):
        assert label in section
    for name in ("design-errors-ideal", "design-errors-laser", "design-wheels-ideal",
                 "design-poles"):
        assert f"figures/{name}.png" in section


def test_full_mode_reaches_the_campaign_section(tmp_path: Path) -> None:
    from analysis.report import campaigns

    assert campaigns.mode(Context(root=tmp_path, full=True)) == "full"
    assert campaigns.SIZES["full"].seeds >= 100
    assert campaigns.mode(Context(root=tmp_path)) == "default"
    with pytest.raises(ValueError):
        Context(root=tmp_path, quick=True, full=True)
    with pytest.raises(SystemExit) as info:
        main(["report", "--quick", "--full", "--out", str(tmp_path / "r")])
    assert info.value.code == 2 and not (tmp_path / "r").exists()


def test_claims_dependency_graph_is_layered_and_shown(built: Path) -> None:
    from analysis.report.claim_graph import layers

    recs = [{"id": "a", "verdict": "proved", "depends_on": []},
            {"id": "b", "verdict": "proved", "depends_on": ["a"]},
            {"id": "c", "verdict": "confirmed", "depends_on": ["a", "b"]},
            {"id": "alone", "verdict": "refuted", "depends_on": []}]
    assert layers(recs) == {"a": 0, "b": 1, "c": 2}
    recs[2]["depends_on"] = ["a"]  # c no longer rests on b: one layer left
    assert layers(recs)["c"] == 1
    md = (built / "index.md").read_text()
    assert "figures/claims-dependencies.png" in md and "are not drawn" in md
