"""An interrupted campaign resumes: a campaign process killed with SIGKILL mid-run leaves
its finished runs on disk, ``--resume`` runs only the others and writes the same
results.csv as an uninterrupted campaign; a folder of another campaign is refused.

The runs are radio-loss in the ideal loop (the numpy loop: about a second each), so that
the kill lands while runs are still going."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from kill_support import sigkill_after

from analysis.cli import main

ARGS = ["campaign", "--fault", "radio-loss", "--seeds", "8", "--localization", "ideal",
        "--duration", "40"]
KILL_AFTER = 2  # finished runs before the kill


def seed_files(out: Path) -> dict[str, tuple[int, bytes]]:
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes())
            for p in sorted((out / "seeds").glob("*.json"))}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "camp"
    assert main([*ARGS, "--workers", "2", "--out", str(out)]) == 0
    return out


def kill_mid_run(out: Path) -> dict[str, tuple[int, bytes]]:
    """Start the campaign in its own process group, SIGKILL the group once
    :data:`KILL_AFTER` runs are on disk; returns the files the kill left."""
    sigkill_after([*ARGS, "--workers", "2", "--out", str(out)], out / "seeds", KILL_AFTER)
    return seed_files(out)


@pytest.mark.slow
def test_sigkilled_campaign_resumes_without_recomputing_a_finished_run(uninterrupted,
                                                                        tmp_path, capsys):
    out = tmp_path / "camp"
    left = kill_mid_run(out)
    assert not (out / "results.csv").exists()
    assert KILL_AFTER <= len(left) < 8, left.keys()
    assert not list((out / "seeds").glob(".*"))  # no half-written file is left as a result
    for name, (_, data) in left.items():
        assert json.loads(data)["row"]["fault"] == "radio-loss", name
    assert main([*ARGS, "--workers", "2", "--resume", "--out", str(out)]) == 0
    assert f"{len(left)} of 8 runs taken from" in capsys.readouterr().out
    timings = json.loads((out / "timings.json").read_text())
    names = sorted(p.name for p in (out / "seeds").glob("*.json"))
    assert len(names) == 8 and timings["resumed"] == len(left)
    assert len(timings["computed"]) == 8 - len(left)
    now = seed_files(out)
    for name, before in left.items():  # the finished runs were not run, nor rewritten
        assert now[name] == before, name
    assert (out / "results.csv").read_bytes() == (uninterrupted / "results.csv").read_bytes()
    assert (out / "summary.json").read_bytes() == (uninterrupted / "summary.json").read_bytes()


def test_resuming_a_finished_campaign_runs_nothing(uninterrupted, tmp_path, capsys):
    before = seed_files(uninterrupted)
    assert main([*ARGS, "--resume", "--out", str(uninterrupted)]) == 0
    assert "8 of 8 runs taken from" in capsys.readouterr().out
    assert json.loads((uninterrupted / "timings.json").read_text())["computed"] == []
    assert seed_files(uninterrupted) == before


@pytest.mark.parametrize("change,needle", [
    (["--seeds", "9"], "seeds 8 (0-7) there, 9 (0-8) here"),
    (["--duration", "50"], "duration_s 40.0 there, 50.0 here"),
    (["--levels", "0.2"], "levels [0.3] there, [0.2] here"),
    (["--tol", "0.05"], "tol 0.02 there, 0.05 here"),
])
def test_resume_into_another_campaigns_folder_is_refused(uninterrupted, change, needle,
                                                         capsys):
    before = seed_files(uninterrupted)
    args = list(ARGS)
    for flag, value in zip(change[::2], change[1::2], strict=True):
        if flag in args:
            args[args.index(flag) + 1] = value
        else:
            args += [flag, value]
    code = main([*args, "--resume", "--out", str(uninterrupted)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "was made by a different campaign" in err and needle in err, err
    assert seed_files(uninterrupted) == before


def test_a_fresh_start_into_a_campaigns_folder_is_refused(uninterrupted, capsys):
    code = main([*ARGS, "--out", str(uninterrupted)])
    err = capsys.readouterr().err
    assert code == 2 and "already holds a campaign (8 of its runs done)" in err
    assert "--resume continues it" in err and len(err.strip().splitlines()) == 1


def test_resume_into_an_empty_folder_starts_the_campaign(tmp_path):
    out = tmp_path / "fresh"
    assert main(["campaign", "--fault", "kidnap", "--seeds", "2", "--localization", "ideal",
                 "--duration", "60", "--workers", "1", "--resume", "--out", str(out)]) == 0
    assert json.loads((out / "timings.json").read_text())["computed"] == [0, 1]
