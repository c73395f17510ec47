"""The README's "Python API" examples run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _api_blocks() -> list[str]:
    text = README.read_text()
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_readme_has_api_examples() -> None:
    blocks = _api_blocks()
    assert len(blocks) >= 3
    assert "ec.simulate(" in blocks[0] and "ec.load_run(" in blocks[0]


@pytest.mark.parametrize("k", range(len(_api_blocks())))
@pytest.mark.slow
def test_readme_api_example_runs(k: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    exec(compile(_api_blocks()[k], f"README.md python block {k}", "exec"), {})
    if k == 0:
        assert (tmp_path / "out/dir/run.npz").is_file()
    if k == 1:
        out = capsys.readouterr().out
        assert "did you mean K_rho" in out and "planner.K_phi" in out
    if k == 2:
        assert (tmp_path / "out/fig4-200s/trajectories.png").is_file()
        # the run ends at the join (t = 200 s): one window, before it, with n = 3
        assert "3 170.0 199.9" in capsys.readouterr().out


def test_front_door_declares_all() -> None:
    import encircle_core as ec

    assert {"simulate", "load_scenario", "load_run", "Run", "Scenario",
            "ConfigError"} <= set(ec.__all__)
    for name in ec.__all__:
        assert getattr(ec, name) is not None
    with pytest.raises(AttributeError):
        ec.no_such_name  # noqa: B018


def _scenario_block() -> str:
    section = README.read_text().split("## Scenario files", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```yaml\n(.*?)```", section, flags=re.S)[0]


def test_readme_scenario_example_is_a_valid_scenario() -> None:
    import encircle_core as ec

    sc = ec.parse_scenario(_scenario_block(), "README")
    assert sc.planner.version == 1 and [e.kind for e in sc.events] == ["join", "kidnap"]


@pytest.mark.parametrize("version, keys", [(2, ("s",)), (3, ("K_Omega", "forcing"))])
def test_readme_scenario_comments_give_valid_versions(version: int, keys: tuple) -> None:
    import encircle_core as ec

    text = _scenario_block().replace("version: 1", f"version: {version}")
    text = text.replace("  Omega: 0.06", "  # Omega")
    for key in keys:
        text = text.replace(f"  # {key}:", f"  {key}:")
    assert ec.parse_scenario(text, "README").planner.version == version
    text = text.replace("  waypoints:", "  waypoints:").replace("# waypoints:", "waypoints:")
    text = text.replace("  position: [0.0, 0.0]", "  # position")
    assert ec.parse_scenario(text, "README").target.waypoints[1] == [100, 0, 0]
