"""Fuzzing the command line in-process (hypothesis): a bad scenario file or bad flags give
exit status 2, one ``encircle CMD: error:`` line per problem, no traceback, and nothing
written (a new ``--out`` stays absent, an existing one unchanged)."""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from test_fuzz_scenario import bad_scenarios, check_lines

from analysis.cli import main


def run(argv):
    """``(exit status, stderr lines)`` of ``encircle ARGV``, argparse's own exits included."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue().splitlines()


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@settings(max_examples=60, deadline=None)
@given(bad_scenarios(), st.booleans())
@pytest.mark.slow
def test_simulate_bad_scenario_file(case, out_exists):
    data, expected = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.yaml"
        path.write_text(yaml.safe_dump(data))
        out = Path(tmp) / "out"
        if out_exists:
            out.mkdir()
            (out / "run.json").write_text("previous")
        before = snapshot(Path(tmp))
        code, lines = run(["simulate", str(path), "--out", str(out), "--duration", "1"])
        assert code == 2
        head = f"encircle simulate: error: {path}: "
        assert all(line.startswith(head) for line in lines), lines
        check_lines([line.removeprefix(head) for line in lines], expected)
        assert snapshot(Path(tmp)) == before
        assert out.exists() == out_exists


BAD_FLAGS = st.sampled_from([
    ["--duration", "-1"], ["--duration", "nan"], ["--duration", "inf"], ["--duration", "x"],
    ["--seed", "-3"], ["--seed", "1.5"], ["--localization", "sonar"], ["--bogus"],
])


@settings(max_examples=40, deadline=None)
@given(BAD_FLAGS, st.sampled_from(["paper-fig4", "paper-fig6", "no-such-scenario"]))
def test_simulate_bad_flags(flags, name):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        code, lines = run(["simulate", name, "--out", str(out), *flags])
        assert code == 2 and len(lines) == 1, lines
        assert "Traceback" not in lines[0] and "error" in lines[0]
        assert not out.exists()


# each is wrong whatever else is given, so no example ever starts a run
ALWAYS_BAD = {
    "--seeds": ["0", "-2", "x", "1.5"], "--levels": ["a", "1,1", "nan", "1,,2", "inf"],
    "--sweep": ["K_phi", "=1", "K_phi=-1", "planner.K_fi=1", "K_phi=", "duration=0"],
    "--tol": ["0", "1.5", "nan", "-0.1"], "--duration": ["0", "inf", "-3", "x"],
    "--hold": ["-1", "0", "5000"], "--workers": ["0", "-1"],
    "--executor": ["threads", "ray", ""], "--fault": ["meteor", "KIDNAP", ""],
    "--localization": ["sonar"], "--scenario": ["nope", "missing.yaml"],
}


@st.composite
def bad_campaign_flags(draw):
    names = draw(st.lists(st.sampled_from(sorted(ALWAYS_BAD)), min_size=1, max_size=3,
                          unique=True))
    flags = []
    for name in names:
        flags += [name, draw(st.sampled_from(ALWAYS_BAD[name]))]
    return flags


@settings(max_examples=60, deadline=None)
@given(bad_campaign_flags(), st.sampled_from(["kidnap", "join", "short-radio", "target-speed"]))
def test_campaign_bad_flags(flags, fault):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        code, lines = run(["campaign", "--fault", fault, "--seeds", "2", "--duration", "50",
                           *flags, "--out", str(out)])
        assert code == 2 and len(lines) == 1, (flags, lines)
        assert lines[0].startswith(("encircle campaign: error: ", "encircle: error"))
        assert not out.exists()
