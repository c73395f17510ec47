"""The report builder (``encircle report``): a full quick build, its claims, figures and
HTML; the atomic swap (a failed build keeps the previous report, a good one replaces it);
refusal to replace a folder that is not a report; the Markdown-to-HTML subset."""

from __future__ import annotations

import json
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


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One quick build of the whole report through the command line."""
    out = tmp_path_factory.mktemp("report") / "reports"
    assert main(["report", "--out", str(out), "--quick", "--no-progress"]) == 0
    return out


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
    for mod in ("claims", "paper_figures", "sensing", "lyapunov", "bench"):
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
    assert len(md) >= 6  # 2 trajectories, Fig. 5, scan, statistics, Lyapunov rates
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
