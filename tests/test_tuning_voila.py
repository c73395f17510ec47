"""The tuning notebook served by Voila and moved in headless Chromium: a slider step
redraws the panel, the laser mode replaces the ideal preview, and nothing is left
running afterwards. The redraw latencies are printed (``pytest -s``), not asserted."""

from __future__ import annotations

import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import jupytext
import pytest

from analysis.report.browser_check import DevTools, find_chromium

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
KERNEL = "encircle-voila-python"
#: Generous bounds for a loaded 2-core machine; the measured figures are printed.
PAGE_SECONDS, REDRAW_SECONDS, LASER_SECONDS = 300.0, 120.0, 300.0

# In the page: remember the panel's first image, and when it changes.
WATCH = """
(() => {
  const img = () => document.querySelector('.encircle-panel img');
  window.__enc = {src: img().src, t0: performance.now(), t1: null};
  if (!window.__encObserver) {
    window.__encObserver = new MutationObserver(() => {
      const im = img();
      if (window.__enc.t1 === null && im && im.src !== window.__enc.src) {
        window.__enc.t1 = performance.now();
      }
    });
    window.__encObserver.observe(document.body, {subtree: true, childList: true,
                                                 attributes: true});
  }
  return true;
})()
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_group(proc: subprocess.Popen) -> None:
    """End Voila and everything it started (the kernel, the laser worker)."""
    for sig, wait in ((signal.SIGTERM, 20), (signal.SIGKILL, 10)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            continue
        end = time.monotonic() + wait
        while time.monotonic() < end:
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                return
            time.sleep(0.2)


@contextmanager
def _serve(tmp_path: Path, client: str):
    """Serve the tuning notebook with ``client`` ("voila" or "lab") on a free loopback
    port; yields ``(url, process, cells)`` and ends the whole process group after."""
    spec = tmp_path / "jupyter" / "kernels" / KERNEL
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "encircle browser test", "language": "python"}))
    nb = jupytext.read(ROOT / "notebooks" / "05-tune-gains.py")
    nb.metadata["kernelspec"] = {"name": KERNEL, "display_name": "encircle browser test",
                                 "language": "python"}
    work = tmp_path / "work"
    work.mkdir()
    jupytext.write(nb, work / "tune.ipynb")
    port = _free_port()
    env = {**os.environ, "JUPYTER_PATH": str(tmp_path / "jupyter"), "MPLBACKEND": "Agg",
           "PYTHONPATH": str(ROOT), "JUPYTER_CONFIG_DIR": str(tmp_path / "config"),
           "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime")}
    env.pop("ENCIRCLE_NOTEBOOK_QUICK", None)
    if client == "voila":
        args = ["-m", "voila", "tune.ipynb", "--no-browser", f"--port={port}",
                "--Voila.ip=127.0.0.1"]
        url = f"http://127.0.0.1:{port}/"
    else:
        args = ["-m", "jupyterlab", "--no-browser", f"--port={port}",
                "--ServerApp.ip=127.0.0.1", "--IdentityProvider.token=",
                "--ServerApp.password=", f"--ServerApp.root_dir={work}", "--allow-root",
                "--LabApp.extension_manager=readonly",
                f"--LabApp.workspaces_dir={tmp_path / 'workspaces'}",
                f"--LabApp.user_settings_dir={tmp_path / 'settings'}"]
        url = f"http://127.0.0.1:{port}/lab/tree/tune.ipynb"
    log = (tmp_path / f"{client}.log").open("wb")
    proc = subprocess.Popen([sys.executable, *args], cwd=work, env=env,
                            stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        end = time.monotonic() + PAGE_SECONDS
        while proc.poll() is None and time.monotonic() < end:
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        assert proc.poll() is None, f"{client} exited: {(tmp_path / f'{client}.log').read_text()}"
        yield url, proc, len(nb.cells)
    finally:
        _stop_group(proc)
        log.close()
    with pytest.raises(ProcessLookupError):
        os.killpg(proc.pid, 0)  # no stray process: the server, its kernel, the worker


class Page:
    """One Chromium tab on the Voila page."""

    def __init__(self, dt: DevTools, url: str) -> None:
        self.dt = dt
        self.target = dt.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = dt.send("Target.attachToTarget", {"targetId": self.target,
                                                         "flatten": True})["sessionId"]
        dt.send("Page.enable", session=self.session)
        dt.send("Emulation.setDeviceMetricsOverride", {"width": 1280, "height": 1000,
                "deviceScaleFactor": 1, "mobile": False}, session=self.session)
        dt.send("Page.navigate", {"url": url}, session=self.session)

    def js(self, expression: str):
        res = self.dt.send("Runtime.evaluate", {"expression": expression,
                                                "returnByValue": True, "awaitPromise": True},
                           session=self.session)
        if "exceptionDetails" in res:
            raise AssertionError(f"page script failed: {res['exceptionDetails']}")
        return res["result"].get("value")

    def wait(self, expression: str, seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            value = self.js(expression)
            if value:
                return value
            time.sleep(0.05)
        return self.js(expression)

    def key(self, selector: str, key: str, code: int) -> None:
        """Focus the slider handle under ``selector`` and press ``key`` on it."""
        assert self.js(f"(() => {{ const h = document.querySelector('{selector} "
                       f".noUi-handle'); if (!h) return false; h.focus(); return true; }})()")
        for kind in ("rawKeyDown", "keyUp"):
            self.dt.send("Input.dispatchKeyEvent", {"type": kind, "key": key, "code": key,
                         "windowsVirtualKeyCode": code, "nativeVirtualKeyCode": code},
                         session=self.session)

    def press(self, key: str, code: int, shift: bool = False) -> None:
        """Press ``key`` wherever the focus is."""
        for kind in ("rawKeyDown", "keyUp"):
            self.dt.send("Input.dispatchKeyEvent", {
                "type": kind, "key": key, "code": key, "modifiers": 8 if shift else 0,
                "windowsVirtualKeyCode": code, "nativeVirtualKeyCode": code},
                session=self.session)

    def run_all(self, cells: int) -> None:
        """JupyterLab: run every cell, Shift+Enter from the first one, once the notebook
        shows them all and its kernel is idle."""
        assert self.wait(f"document.querySelectorAll('.jp-Notebook .jp-Cell').length >= "
                         f"{cells} && (document.querySelector('#jp-main-statusbar') || "
                         "{innerText: ''}).innerText.includes('| Idle')", PAGE_SECONDS)
        assert self.js("(() => { const c = document.querySelector('.jp-Notebook .jp-Cell');"
                       " if (!c) return false; c.click(); return true; })()")
        self.press("Escape", 27)  # command mode
        for _ in range(cells):
            self.press("Enter", 13, shift=True)
            time.sleep(0.3)

    def type_into(self, selector: str, text: str) -> None:
        """Set a text input's value as typing does (its input and change events)."""
        assert self.js(f"(() => {{ const i = document.querySelector('{selector}'); "
                       f"if (!i) return false; i.focus(); i.value = {json.dumps(text)}; "
                       "i.dispatchEvent(new Event('input', {bubbles: true})); "
                       "i.dispatchEvent(new Event('change', {bubbles: true})); "
                       "return true; })()")

    def status(self) -> str:
        return self.js("document.querySelector('.encircle-status').innerText") or ""

    def click(self, text: str) -> None:
        assert self.js("(() => { const b = Array.from(document.querySelectorAll('button'))"
                       f".find(b => b.innerText.trim() === '{text}'); if (!b) return false;"
                       " b.click(); return true; })()")

    def redraw(self, selector: str, key: str, code: int, seconds: float) -> float | None:
        """Press ``key`` on a slider; the seconds until the panel's image changed."""
        self.js(WATCH)
        self.key(selector, key, code)
        if not self.wait("window.__enc.t1 !== null", seconds):
            return None
        return self.js("(window.__enc.t1 - window.__enc.t0) / 1000")


def _chromium() -> DevTools:
    binary = find_chromium()
    if binary is None:
        pytest.fail("Chromium not found (Debian package chromium): this check needs it")
    return DevTools(binary, timeout=PAGE_SECONDS)


def _steps(page: Page, proc: subprocess.Popen, client: str) -> None:
    """n to 10, then five R steps, each a redraw; prints the latencies."""
    shown = page.wait("document.querySelector('.encircle-panel img') !== null", PAGE_SECONDS)
    assert shown, f"the panel never showed ({client} exit status {proc.poll()})"
    # n to its maximum (10): End on the n slider, one update
    assert page.redraw(".encircle-n", "End", 35, REDRAW_SECONDS) is not None
    assert page.wait("document.querySelector('.encircle-panel').innerText"
                     ".includes('sliders-v1-n10')", REDRAW_SECONDS)
    latencies = []
    for _ in range(5):  # R 0.50 -> 0.55 -> ... -> 0.75, each a redraw
        got = page.redraw(".encircle-R", "ArrowRight", 39, REDRAW_SECONDS)
        assert got is not None, f"no redraw within {REDRAW_SECONDS:g} s: {page.status()}"
        latencies.append(got)
        assert page.wait("document.querySelector('.encircle-status').innerText"
                         ".startsWith('updated in')", REDRAW_SECONDS)
    readout = page.js("document.querySelector('.encircle-R .widget-readout').innerText")
    assert readout.strip() == "0.75"
    print(f"\n{client} + Chromium, n = 10, 200 s, ideal: redraw after a slider step "
          f"{', '.join(f'{x:.2f}' for x in latencies)} s (median "
          f"{statistics.median(latencies):.2f} s); last kernel update: {page.status()}; "
          f"load average {os.getloadavg()[0]:.1f}")


def _gains_files(page: Page, work: Path) -> None:
    """A refused gains file is one status line; an export is a file load_gains reads."""
    from analysis.design.gainsfile import load_gains

    (work / "bad.json").write_text('{"gains": {"K_roh": 0.2}}')
    page.type_into(".encircle-gains-file input", "bad.json")
    page.click("Start from design")
    assert page.wait("document.querySelector('.encircle-status').innerText"
                     ".includes('unknown gain')", REDRAW_SECONDS), page.status()
    assert page.status().startswith("gains not loaded:") and "\n" not in page.status().strip()
    assert "Traceback" not in page.js("document.body.innerText")
    page.type_into(".encircle-gains-file input", "tuned.json")
    page.click("Export gains")
    assert page.wait("document.querySelector('.encircle-status').innerText"
                     ".startsWith('wrote')", REDRAW_SECONDS), page.status()
    assert load_gains(work / "tuned.json")["Omega"] == 0.06


def test_voila_redraws_the_panel_on_a_slider_step_and_runs_the_laser(tmp_path: Path) -> None:
    with _serve(tmp_path, "voila") as (url, proc, _cells):
        dt = _chromium()
        try:
            page = Page(dt, url)
            _steps(page, proc, "Voila")
            _gains_files(page, tmp_path / "work")
            # laser mode: the ideal preview at once, then the laser run replaces it
            assert page.redraw(".encircle-duration", "Home", 36, REDRAW_SECONDS) is not None
            page.click("laser")
            assert page.wait("document.querySelector('.encircle-status').innerText"
                             ".includes('laser run')", REDRAW_SECONDS), page.status()
            t0 = time.monotonic()
            assert page.wait("document.querySelector('.encircle-panel').innerText"
                             ".includes('laser localization')", LASER_SECONDS), page.status()
            print(f"laser run (n = 10, 30 s) shown {time.monotonic() - t0:.1f} s after the "
                  f"preview: {page.status()}")
        finally:
            dt.close()
        assert proc.poll() is None, "Voila stopped during the test"


def test_jupyterlab_redraws_the_panel_on_a_slider_step(tmp_path: Path) -> None:
    with _serve(tmp_path, "lab") as (url, proc, cells):
        dt = _chromium()
        try:
            page = Page(dt, url)
            assert page.wait("document.querySelector('.jp-Notebook .jp-Cell') !== null",
                             PAGE_SECONDS), f"JupyterLab did not open the notebook: {url}"
            page.run_all(cells)
            _steps(page, proc, "JupyterLab")
        finally:
            dt.close()
        assert proc.poll() is None, "JupyterLab stopped during the test"
