"""The report's campaign section, in quick mode: tables, figures, the breakdown curve, and
the faults it cannot run listed as missing inputs with their reasons."""

from types import SimpleNamespace

from analysis.report import campaigns
from analysis.report.base import Context


def test_quick_section(tmp_path):
    res = campaigns.build(Context(root=tmp_path, quick=True))
    md = res.markdown
    assert md.startswith(f"## {campaigns.TITLE}")
    assert "quick mode" in md and "1 seed(s) per fault" in md
    assert "| kidnap | 1 count |" in md and "| short-radio | 1.6 ratio |" in md
    # 0.1 x holds, 1.5 x breaks down (ideal loop, 60 s)
    assert "breaks down (success below 50%) from 1.5 x" in md and "held up to 0.1 x" in md
    for fig in res.figures:
        assert (tmp_path / fig).read_bytes()[:4] == b"\x89PNG"
    assert res.missing == [] and res.errors == []  # quick mode runs supported faults only


def test_modes():
    assert campaigns.mode(SimpleNamespace(quick=True, full=True)) == "quick"
    assert campaigns.mode(SimpleNamespace(quick=False, full=False)) == "default"
    assert campaigns.mode(SimpleNamespace(quick=False, full=True)) == "full"
    assert campaigns.SIZES["full"].seeds >= 100 and campaigns.SIZES["full"].executor == "dask"
