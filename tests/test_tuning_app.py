"""The tuning notebook's widgets (analysis.notebook_support.tuning_app), driven in
process as a front end would: slider moves, scenario files, gains files, laser mode."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import numpy as np
import pytest

import encircle_core as ec
from analysis.cli import main as cli
from analysis.notebook_support.laser_worker import Cancelled, LaserWorker, run_watched
from analysis.notebook_support.tuning_app import FILE, SLIDERS, TuningApp
from analysis.tuning import scenario_from_sliders
from encircle_core.sim.scenario import builtin_text

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "05-tune-gains.py"
IMG = re.compile(r'src="data:image/png;base64,([^"]+)"')


@pytest.fixture
def app():
    a = TuningApp(n=3, duration=40.0)
    yield a
    a.close()


def _panel_images(a: TuningApp) -> list[str]:
    (out,) = a.out.outputs
    return IMG.findall(out["data"]["text/html"])


def _wait(predicate, seconds: float = 180.0) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.1)
    return predicate()


def test_a_slider_move_replaces_the_output_widget_panel(app: TuningApp) -> None:
    before = _panel_images(app)
    assert before and app.result.run.scenario.planner.R == 0.5
    app.controls["R"].value = 0.55
    after = _panel_images(app)
    assert after and after[0] != before[0]
    assert app.result.run.scenario.planner.R == 0.55
    assert app.message.startswith("updated in") and app.mode == "ideal"


def test_the_notebook_redraws_through_widgets_not_a_display_handle() -> None:
    text = NOTEBOOK.read_text()
    assert "display_id" not in text and "handle.update" not in text
    assert "TuningApp" in text


def test_exported_gains_are_what_simulate_gains_applies(app: TuningApp, tmp_path: Path,
                                                        capsys) -> None:
    app.set(scenario="paper-fig4", K_phi=0.25, Kp=1.5, xi_min=0.004, duration=40.0)
    app.gains_file.value = str(tmp_path / "tuned.json")
    assert app.export_gains() == tmp_path / "tuned.json"
    saved = json.loads((tmp_path / "tuned.json").read_text())
    assert saved["gains"] == {"K_rho": 0.1, "K_phi": 0.25, "Omega": 0.06, "Kp": 1.5,
                              "Kd": 2.0, "xi_min": 0.004}
    assert saved["tuned"]["scenario"] == "paper-fig4" and saved["tuned"]["version"] == 1
    code = cli(["simulate", "paper-fig4", "--localization", "ideal", "--duration", "40",
                "--gains", str(tmp_path / "tuned.json"), "--out", str(tmp_path / "run")])
    assert code == 0
    ran = ec.load_run(tmp_path / "run")
    assert ran.scenario.planner.K_phi == 0.25 and ran.scenario.tracker.xi_min == 0.004
    assert np.allclose(ran.arrays["pose"], app.result.run.arrays["pose"], equal_nan=True)


def test_start_from_design_sets_the_sliders_and_widens_a_range(app: TuningApp,
                                                               tmp_path: Path) -> None:
    design = {"gains": {"K_rho": 0.2, "K_phi": 3.5, "s": 9.0, "Kp": 1.2, "Kd": 2.5},
              "objective": 1.0, "predicted": {"settle_time": 20.0}, "solver": {}}
    (tmp_path / "gains.json").write_text(json.dumps(design))
    app.gains_file.value = str(tmp_path / "gains.json")
    assert app.start_from_design()
    p = app.result.run.scenario.planner
    assert (p.version, p.K_rho, p.K_phi, p.s) == (2, 0.2, 3.5, 9.0)
    assert app.controls["K_phi"].max == 3.5 and app.controls["K_phi"].value == 3.5
    assert app.result.run.scenario.tracker.Kd == 2.5 and "started from" in app.message


@pytest.mark.parametrize("content, word", [
    ({"gains": {"K_roh": 0.2}}, "unknown gain 'K_roh'"),
    ({"gains": {"K_phi": -1.0}}, "K_phi must be"),
    ({"gains": {"s": 9.0, "K_Omega": 0.1}}, "different planner versions"),
    ("{not json", "not valid JSON")])
def test_a_refused_gains_file_is_one_line_and_changes_nothing(app: TuningApp, tmp_path: Path,
                                                              content, word: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    app.gains_file.value = str(path)
    values, page = app.values(), app.html
    assert not app.start_from_design()
    assert word in app.message and "\n" not in app.message and "Traceback" not in app.message
    assert app.message.startswith("gains not loaded:")
    assert app.values() == values and app.html == page


def test_export_writes_nothing_on_error(app: TuningApp, tmp_path: Path) -> None:
    (tmp_path / "old.json").write_text('{"gains": {"K_phi": 0.3}}')
    app.gains_file.value = str(tmp_path / "old.json")
    app.controls["Omega"].value = 0.0  # refused: a standing reference
    assert app.export_gains() is None
    assert "Omega must be nonzero" in app.message and "\n" not in app.message
    assert (tmp_path / "old.json").read_text() == '{"gains": {"K_phi": 0.3}}'
    app.gains_file.value = str(tmp_path)  # a folder
    app.controls["Omega"].value = 0.06
    assert app.export_gains() is None and app.message.startswith("gains not exported")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.json"]  # no temporary left


@pytest.mark.slow
def test_a_scenario_file_sets_the_sliders_from_its_gains(app: TuningApp,
                                                         tmp_path: Path) -> None:
    text = builtin_text("paper-fig4").replace("K_phi: 0.1", "K_phi: 0.3")
    assert "K_phi: 0.3" in text
    (tmp_path / "mine.yaml").write_text(text)
    app.source.value = "paper-fig4"
    app.controls["K_phi"].value = 0.25
    app.scenario_file.value = str(tmp_path / "mine.yaml")  # typed: not chosen yet
    assert app.controls["K_phi"].value == 0.25 and app.base.name == "paper-fig4"
    app.source.value = FILE
    assert app.controls["K_phi"].value == 0.3 and app.controls["n"].disabled
    assert len(app.result.run.scenario.robots) == 4  # its robots, not the sliders' team
    app.scenario_file.value = str(tmp_path / "missing.yaml")
    assert app.message.startswith("scenario not loaded:") and "missing.yaml" in app.message
    assert "\n" not in app.message
    app.source.value = SLIDERS
    assert app.base is None and len(app.result.run.scenario.robots) == app.values()["n"]
    assert not app.controls["n"].disabled


@pytest.mark.slow
def test_values_set_while_held_give_one_update(app: TuningApp) -> None:
    calls = []
    original = app.refresh
    app.refresh = lambda: (calls.append(app._held == 0), original())  # type: ignore
    app.set(scenario="paper-fig4", K_phi=0.2, Kp=1.5)  # the scenario sets sliders too
    assert calls.count(True) == 1  # updates asked for while held do nothing
    assert (app.result.run.scenario.planner.K_phi, app.result.run.scenario.tracker.Kp) == \
        (0.2, 1.5)


def test_a_refused_slider_value_is_shown_as_one_line(app: TuningApp) -> None:
    app.set(Omega=0.0)
    assert app.message.startswith("not run:") and "Omega must be nonzero" in app.message
    assert "not run" in app.html and app.result is None


def test_watched_laser_run_is_the_simulate_run() -> None:
    sc = scenario_from_sliders(n=3, duration=4.0, seed=2)
    seen: list[float] = []
    ours = run_watched(sc, seen.append)
    ref = ec.simulate(sc, localization="laser")
    for key in ("pose", "est_polar", "cmd", "hypotheses"):
        assert np.array_equal(ours.arrays[key], ref.arrays[key], equal_nan=True), key
    assert seen[0] == 0.0 and seen[-1] == pytest.approx(1.0) and seen == sorted(seen)

    def stop(fraction: float) -> None:
        if fraction > 0.5:
            raise Cancelled

    with pytest.raises(Cancelled):
        run_watched(sc, stop)


@pytest.mark.slow
def test_laser_mode_previews_ideal_then_shows_the_laser_run(app: TuningApp) -> None:
    app.set(duration=8.0)
    app.localization.value = "laser"
    assert app.mode == "ideal" and "laser run under way" in app.message  # at once
    assert _wait(lambda: app.mode == "laser"), app.message
    sc = app.result.run.scenario
    ref = ec.simulate(sc, localization="laser")
    assert np.array_equal(app.result.run.arrays["pose"], ref.arrays["pose"], equal_nan=True)
    assert app.progress.value == 1.0 and "laser run shown" in app.message
    assert "laser localization" in app.html


@pytest.mark.slow
def test_a_new_move_cancels_the_laser_run_under_way() -> None:
    events: list[tuple[str, int]] = []
    worker = LaserWorker(lambda j, f: events.append(("progress", j)),
                         lambda j, r: events.append(("done", j)),
                         lambda j, m: events.append(("error", j)))
    try:
        long = worker.submit(scenario_from_sliders(n=3, duration=600.0))
        assert _wait(lambda: ("progress", long) in events), "the first run never started"
        short = worker.submit(scenario_from_sliders(n=3, duration=2.0))
        assert _wait(lambda: ("done", short) in events)
        assert ("done", long) not in events and worker.latest == short
        pid = worker.pid
    finally:
        worker.close()
    assert pid is not None and worker.pid is None
    with pytest.raises(ProcessLookupError):
        import os

        os.kill(pid, 0)


def _gone(pid: int) -> bool:
    """The process ``pid`` has exited (a zombie waiting to be reaped counts)."""
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return True
    return "\nState:\tZ" in state


@pytest.mark.slow
def test_the_laser_worker_exits_when_its_parent_is_killed() -> None:
    import os
    import signal
    import subprocess
    import sys

    script = (
        "import time\n"
        "from analysis.notebook_support.laser_worker import LaserWorker\n"
        "from analysis.tuning import scenario_from_sliders\n"
        "got = []\n"
        "w = LaserWorker(lambda j, f: got.append(f), lambda j, r: None, lambda j, m: None)\n"
        "w.submit(scenario_from_sliders(n=3, duration=900.0))\n"
        "while not got: time.sleep(0.05)\n"
        "print(w.pid, flush=True)\n"
        "time.sleep(600)\n")
    env = {**os.environ, "PYTHONPATH": str(NOTEBOOK.parents[1])}
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                              text=True, env=env)
    try:
        pid = int(parent.stdout.readline())
        assert not _gone(pid)  # running its laser run
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=30)
        assert _wait(lambda: _gone(pid), 30.0), "the worker outlived its parent"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
