"""The tuning notebook's widgets and what they do (notebook ``05-tune-gains``).

Choices (docs/architecture.md, "Live tuning"):

* **Redraw through widget state.** The panel is an ``Output`` widget whose ``outputs``
  are replaced whole on every update (one trait change), which JupyterLab, Voila and any
  widget front end render; no ``display_id`` handle, which some clients never re-render.
  The same outputs are what a headless run records.
* **Ideal at once, laser after.** Every update runs the ideal loop (compiled where it
  models the scenario) and shows it; in laser mode the same scenario then goes to the
  laser worker (:mod:`.laser_worker`), whose result replaces the preview, with its
  progress in a bar; a newer update cancels it.
* **Bad input is one line** in the status line (a scenario file, a gains file, a value
  the scenario refuses, a run that cannot go on), never a traceback; nothing is changed
  or written when it fails (gains files are written atomically).
"""

from __future__ import annotations

import html
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import ipywidgets as widgets

from analysis.design.gainsfile import load_gains, save_gains
from analysis.notebook_support.display import figure_png, html_table, panel
from analysis.notebook_support.laser_worker import LaserWorker
from analysis.notebook_support.live_figure import LiveFigure
from analysis.tuning import (
    DEFAULTS,
    TuneResult,
    gains_file_content,
    gains_of,
    scenario_from_sliders,
    slider_values_from_gains,
    slider_values_of,
    summarize_run,
    tune_update,
)
from encircle_core.errors import ConfigError, SimulationError
from encircle_core.sim.scenario import Scenario, builtin_names, load_scenario

__all__ = ["FILE", "SLIDERS", "TuningApp"]

SLIDERS = "team from the sliders"
FILE = "scenario file (path below)"

#: name: (label, min, max, step); ``n`` is an integer slider.
RANGES: dict[str, tuple[str, float, float, float]] = {
    "n": ("n", 2, 10, 1), "R": ("R [m]", 0.2, 2.0, 0.05),
    "K_rho": ("K_rho", 0.01, 1.0, 0.01), "K_phi": ("K_phi", 0.01, 2.0, 0.01),
    "Omega": ("Omega", -0.3, 0.3, 0.005), "s": ("s [s]", 1.0, 60.0, 0.5),
    "K_Omega": ("K_Omega", 0.0005, 0.2, 0.0005), "Kp": ("Kp", 0.1, 5.0, 0.1),
    "Kd": ("Kd", 0.1, 5.0, 0.1), "xi_min": ("xi_min [m/s]", 0.001, 0.05, 0.001),
    "dt": ("dt [s]", 0.01, 0.5, 0.01), "noise": ("noise [rad]", 0.0, 0.1, 0.005),
    "duration": ("duration [s]", 30.0, 1000.0, 10.0)}
START = {**DEFAULTS, "noise": 0.0, "duration": 200.0}
_STYLE = {"description_width": "90px"}


def _slider(name: str) -> widgets.Widget:
    label, lo, hi, step = RANGES[name]
    kind = widgets.IntSlider if name == "n" else widgets.FloatSlider
    w = kind(value=START[name], min=lo, max=hi, step=step, description=label,
             continuous_update=False, style=_STYLE, layout=widgets.Layout(width="430px"))
    if name in ("K_Omega", "xi_min"):
        w.readout_format = ".4f"
    return w


class TuningApp:
    """The sliders, the scenario choice, the laser mode, the gains files and the panel.

    Parameters
    ----------
    draw
        Run the first update now (the notebook does; tests may not).
    **initial
        Slider values to start from (names of :data:`RANGES` and ``version``).

    Attributes
    ----------
    widget
        The whole interface (``display(app.widget)``).
    html
        The panel's HTML as last shown; ``message`` the status line as plain text.
    result, mode
        The :class:`~analysis.tuning.TuneResult` shown and its localization.
    seconds
        How long the last ideal update took in this process (simulate, summarize, draw).
    """

    def __init__(self, *, draw: bool = True, **initial: Any) -> None:
        self.controls: dict[str, widgets.Widget] = {
            "version": widgets.Dropdown(options=[1, 2, 3], value=START["version"],
                                        description="version", style=_STYLE)}
        self.controls.update({name: _slider(name) for name in RANGES})
        self.source = widgets.Dropdown(options=[SLIDERS, *builtin_names(), FILE],
                                       value=SLIDERS, description="scenario", style=_STYLE,
                                       layout=widgets.Layout(width="430px"))
        self.scenario_file = widgets.Text(placeholder="my_scenario.yaml", description="file",
                                          continuous_update=False, style=_STYLE,
                                          layout=widgets.Layout(width="430px"))
        self.localization = widgets.ToggleButtons(options=["ideal", "laser"], value="ideal",
                                                  description="localization", style=_STYLE)
        self.full = widgets.Checkbox(value=False, description="full figures (slower)")
        self.progress = widgets.FloatProgress(value=0.0, min=0.0, max=1.0,
                                              description="laser", style=_STYLE)
        self.status = widgets.HTML()
        self.gains_file = widgets.Text(value="tuned-gains.json", description="gains file",
                                       style=_STYLE, layout=widgets.Layout(width="430px"))
        self.export_button = widgets.Button(description="Export gains")
        self.design_button = widgets.Button(description="Start from design")
        self.out = widgets.Output()
        for name, w in self.controls.items():
            w.add_class(f"encircle-{name}")
        self.out.add_class("encircle-panel")
        self.status.add_class("encircle-status")
        self.gains_file.add_class("encircle-gains-file")
        self.widget = widgets.VBox([
            widgets.HBox([widgets.VBox([self.source, self.scenario_file, self.localization,
                                        self.full, self.progress]),
                          widgets.VBox([self.gains_file,
                                        widgets.HBox([self.export_button,
                                                      self.design_button])])]),
            widgets.HBox([widgets.VBox(list(self.controls.values())[:7]),
                          widgets.VBox(list(self.controls.values())[7:])]),
            self.status, self.out])
        self.html, self.message, self.mode = "", "", "ideal"
        self.result: TuneResult | None = None
        self.seconds = float("nan")
        self.base: Scenario | None = None
        self._held = 0
        self._lock = threading.RLock()
        self._figure = LiveFigure()
        self._files = tempfile.TemporaryDirectory(prefix="encircle-tune-")
        self._laser: dict[int, tuple[float, bool, float]] = {}
        self._worker = LaserWorker(self._laser_progress, self._laser_done, self._laser_error)
        with self.held():
            for name, value in initial.items():
                self._set(name, value)
        for w in (*self.controls.values(), self.localization, self.full):
            w.observe(lambda _change: self.refresh(), "value")
        self.source.observe(lambda _change: self.choose_source(), "value")
        self.scenario_file.observe(
            lambda _change: self.choose_source() if self.source.value == FILE else None,
            "value")
        self.export_button.on_click(lambda _button: self.export_gains())
        self.design_button.on_click(lambda _button: self.start_from_design())
        if draw:
            self.refresh()

    # -- values ------------------------------------------------------------------------

    @contextmanager
    def held(self) -> Iterator[None]:
        """Set several values with one update at the end (none while held; nests)."""
        self._held += 1
        try:
            yield
        finally:
            self._held -= 1

    def _set(self, name: str, value: Any) -> None:
        if name not in self.controls:
            raise ConfigError(f"no slider named {name!r}")
        w = self.controls[name]
        if isinstance(w, widgets.Dropdown):
            w.value = value
            return
        if value > w.max:  # a designed gain beyond the slider's range widens it
            w.max = value
        if value < w.min:
            w.min = value
        w.value = value

    def values(self) -> dict[str, Any]:
        """The current slider values by name."""
        return {name: w.value for name, w in self.controls.items()}

    def set(self, **values: Any) -> None:
        """Set sliders (and ``scenario``, a :data:`SLIDERS`, built-in or :data:`FILE`
        choice) as a user would, with one update."""
        source = values.pop("scenario", None)
        with self.held():
            if source is not None:
                self.source.value = source
            for name, value in values.items():
                self._set(name, value)
        self.refresh()

    def build(self, **overrides: Any) -> Scenario:
        """The scenario of the current values (with ``overrides``).

        Raises
        ------
        ConfigError
            For a value the scenario refuses (one line).
        """
        v = {**self.values(), **overrides}
        v.pop("noise")
        duration = v.pop("duration")
        if self.base is not None:
            v["n"] = None
        return scenario_from_sliders(**v, duration=duration, base=self.base)

    # -- actions -----------------------------------------------------------------------

    def refresh(self) -> None:
        """One update: the ideal run shown now, then the laser run when asked for."""
        if self._held:
            return
        self._worker.cancel()
        t0 = time.perf_counter()
        noise, full = float(self.controls["noise"].value), bool(self.full.value)
        try:
            sc = self.build()
            res = tune_update(sc, noise=noise, backend="compiled")
        except (ConfigError, SimulationError) as exc:
            self._show_error("not run", exc)
            return
        self._show(res, "ideal", full)
        self.seconds = time.perf_counter() - t0
        if self.localization.value == "laser":
            self.progress.value = 0.0
            job = self._worker.submit(sc)
            self._laser[job] = (noise, full, time.perf_counter())
            self._say(f"ideal preview shown ({self.seconds:.2f} s); laser run under way")
        else:
            self.progress.value = 0.0
            self._say(f"updated in {self.seconds:.2f} s (ideal)")

    def choose_source(self) -> None:
        """Load the chosen scenario and set the sliders from its gains."""
        choice = self.source.value
        if choice == SLIDERS:
            self.base = None
            self.controls["n"].disabled = False
            self.refresh()
            return
        name = self.scenario_file.value.strip() if choice == FILE else choice
        if not name:
            self._say("enter the path of a scenario file (YAML) in 'file'", error=True)
            return
        try:
            base = load_scenario(name)
        except ConfigError as exc:
            self._show_error("scenario not loaded", exc)
            return
        self.base = base
        self.controls["n"].disabled = True  # the scenario's robots make the team
        with self.held():
            for key, value in slider_values_of(base).items():
                self._set(key, value)
        self.refresh()

    def export_gains(self) -> Path | None:
        """Write the gains of the current values to the gains file (atomically);
        returns its path, ``None`` when nothing was written."""
        path = Path(self.gains_file.value.strip())
        try:
            if not self.gains_file.value.strip():
                raise ConfigError("give the gains file a name")
            content = gains_file_content(self.build())
            save_gains(path, content)
        except ConfigError as exc:
            self._show_error("gains not exported", exc, keep_panel=True)
            return None
        except OSError as exc:
            self._say(f"gains not exported: cannot write {str(path)!r}: "
                      f"{exc.strerror or exc}", error=True)
            return None
        shown = ", ".join(f"{k} = {v:g}" for k, v in content["gains"].items())
        self._say(f"wrote {path}: {shown}")
        return path

    def start_from_design(self) -> bool:
        """Set the sliders from the gains file (one written by ``encircle design`` or by
        :meth:`export_gains`); nothing changes when it is refused. Returns success."""
        try:
            gains = load_gains(self.gains_file.value.strip())
            values = slider_values_from_gains(gains, self.controls["version"].value)
            self.build(**values)  # refused values change nothing
        except ConfigError as exc:
            self._show_error("gains not loaded", exc, keep_panel=True)
            return False
        with self.held():
            for key, value in values.items():
                self._set(key, value)
        self.refresh()
        shown = ", ".join(f"{k} = {v:g}" for k, v in gains.items())
        self._say(f"started from {self.gains_file.value.strip()}: {shown}; {self.message}")
        return True

    def close(self) -> None:
        """Stop the laser worker, remove the figure files, close the widgets."""
        self._worker.close()
        self._files.cleanup()
        stack = [self.widget]
        while stack:
            w = stack.pop()
            stack += list(getattr(w, "children", ()))
            w.close()

    # -- the laser worker's callbacks (listener thread) --------------------------------

    def _laser_progress(self, job: int, fraction: float) -> None:
        self.progress.value = fraction
        self._say(f"ideal preview shown; laser run {100 * fraction:.0f}%")

    def _laser_done(self, job: int, run: Any) -> None:
        noise, full, t0 = self._laser.pop(job, (0.0, False, time.perf_counter()))
        try:
            res = summarize_run(run, noise=noise)
        except ConfigError as exc:
            self._show_error("laser run not shown", exc)
            return
        if self._show(res, "laser", full, job=job):
            self.progress.value = 1.0
            self._say(f"laser run shown ({time.perf_counter() - t0:.1f} s after the move)")

    def _laser_error(self, job: int, message: str) -> None:
        self._laser.pop(job, None)
        self._say(f"laser run failed: {message}", error=True)

    # -- showing -----------------------------------------------------------------------

    def _say(self, text: str, error: bool = False) -> None:
        self.message = text
        colour = "#b00020" if error else "#333"
        self.status.value = f'<span style="color:{colour}">{html.escape(text)}</span>'

    def _show_error(self, what: str, exc: Exception, keep_panel: bool = False) -> None:
        line = " ".join(str(exc).split())
        self._say(f"{what}: {line}", error=True)
        if not keep_panel:
            self._publish(panel(f"<p><b>{html.escape(what)}:</b> {html.escape(line)}</p>"),
                          None, "ideal")

    def _show(self, res: TuneResult, mode: str, full: bool, job: int | None = None) -> bool:
        with self._lock:
            if job is not None and job != self._worker.latest:
                return False  # a newer move came while this run was summarised
            self._publish(self._panel(res, mode, full), res, mode)
            return True

    def _publish(self, page: str, res: TuneResult | None, mode: str) -> None:
        with self._lock:
            self.html, self.result, self.mode = page, res, mode
            self.out.outputs = ({"output_type": "display_data", "metadata": {},
                                 "data": {"text/html": page,
                                          "text/plain": f"tuning panel ({mode})"}},)

    def _panel(self, res: TuneResult, mode: str, full: bool) -> str:
        from analysis import plot_run
        from analysis.notebook_support.figures import eigen_map_figure

        sc = res.run.scenario
        title = (f"{sc.name}: Version {sc.planner.version}, {sc.duration:.0f} s, "
                 f"dt = {sc.dt:g} s, {mode} localization")
        parts: list[Any] = [f"<h3>{html.escape(title)}</h3>",
                            self._figure.png(res, title)]
        if res.rows:
            parts.append(html_table(
                ["window", "n", "quantity", "expected", "ours (mean)", "ours: max rel. error"],
                res.rows, caption="steady state (last 30 s before each event and at the end)"))
        else:
            parts.append("<p>no steady-state window: no stretch of 30 s between events</p>")
        wheel = "AT THE LIMIT" if res.saturated_fraction > 0 else "within the limit"
        parts.append(f"<p>peak wheel speed {res.peak_wheel_speed:.3f} m/s, limit "
                     f"{res.wheel_limit:.3f} m/s: {wheel} "
                     f"({100 * res.saturated_fraction:.2f}% of the robot-samples saturated)"
                     f"</p><p>gains: {html.escape(str(gains_of(sc)))}</p>")
        if res.noise is not None:
            nz = res.noise
            parts.append(html_table(
                ["n", "noise [rad]", "L2 gain", "measured: worst-case sinusoid",
                 "measured: white noise", "rms phase error (white)", "bound gain x rms(w)"],
                [[nz["n"], nz["noise"], nz["gain"], nz["worst"], nz["white"],
                  nz["rms_error_white"], nz["rms_bound_white"]]],
                caption="noise on the broadcast phases: implemented planner vs L2 gain"))
        if full:
            parts += plot_run(res.run, Path(self._files.name) / f"{sc.name}-{mode}")
            if res.spectrum is not None:
                parts.append(figure_png(eigen_map_figure(res.spectrum)))
        return panel(*parts)
