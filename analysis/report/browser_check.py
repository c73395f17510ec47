"""Open a built report in headless Chromium and check what a reader would see.

``python -m analysis.report.browser_check REPORT_DIR`` loads ``REPORT_DIR/index.html`` and
every local HTML page it links (the notebook pages), and fails when a page

* logs a console error, throws an uncaught exception or fails to load a resource;
* requests anything over the network (the report must read offline);
* shows an image that did not load (``naturalWidth == 0``);
* links a local file that does not exist, or an ``#anchor`` that no element carries;
* is wider than the window (a table or a formula overflowing the page);
* holds MathML that the browser does not lay out (a fraction whose numerator is not above
  its denominator means the ``<math>`` was shown as plain text).

Choices: Chromium is driven through its DevTools protocol over ``--remote-debugging-pipe``
(JSON messages separated by NUL bytes on file descriptors 3 and 4), so no websocket library
and no browser download are needed; the window is 1024 x 900 px; every ``<details>`` block
is opened before measuring, so folded content is checked too. Exit status: 0 when every
page passes, 1 when a check fails (one line per problem), 2 for bad input (no report, no
Chromium).
"""

from __future__ import annotations

import argparse
import base64
import fcntl
import json
import os
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlsplit

WIDTH, HEIGHT = 1024, 900
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

# Runs in the page after its load event: open every <details>, wait for the images, measure.
PROBE = """
(async () => {
  document.querySelectorAll('details').forEach(d => { d.open = true; });
  const imgs = Array.from(document.images);
  await Promise.race([
    Promise.all(imgs.map(im => im.complete ? null
      : new Promise(r => { im.addEventListener('load', r); im.addEventListener('error', r); }))),
    new Promise(r => setTimeout(r, 15000))]);
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  const fracs = Array.from(document.querySelectorAll('mfrac'));
  const flat = fracs.filter(f => f.children.length === 2 &&
    f.children[0].getBoundingClientRect().bottom > f.children[1].getBoundingClientRect().top + 1);
  const maths = Array.from(document.querySelectorAll('math'));
  return {
    images: imgs.map(im => ({src: im.getAttribute('src'), url: im.src, ok: im.complete &&
                             im.naturalWidth > 0})),
    links: Array.from(document.querySelectorAll('a[href]')).map(a => a.href),
    ids: Array.from(document.querySelectorAll('[id], a[name]')).map(e => e.id || e.name),
    scrollWidth: document.documentElement.scrollWidth,
    innerWidth: window.innerWidth,
    math: maths.length,
    mathEmpty: maths.filter(m => m.getBoundingClientRect().width === 0).length,
    fractions: fracs.length,
    flatFractions: flat.length,
  };
})()
"""


class BrowserError(RuntimeError):
    """Chromium could not be started or stopped answering."""


class DevTools:
    """A Chromium child process and its DevTools protocol pipe."""

    def __init__(self, binary: str, timeout: float = 60.0) -> None:
        self.timeout = timeout
        self._profile = tempfile.mkdtemp(prefix="encircle-chromium-")
        cmd_r, self._cmd_w = os.pipe()  # we write commands, Chromium reads them on fd 3
        self._out_r, out_w = os.pipe()  # Chromium writes on fd 4, we read

        def fds() -> None:  # in the child, before exec: the pipe ends become fds 3 and 4
            high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (cmd_r, out_w)]
            for target, fd in zip((3, 4), high, strict=True):
                os.dup2(fd, target)  # a dup2 onto another number is inheritable

        args = [binary, "--headless", "--remote-debugging-pipe", "--no-sandbox",
                "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
                "--no-default-browser-check", "--disable-extensions", "--mute-audio",
                f"--user-data-dir={self._profile}", f"--window-size={WIDTH},{HEIGHT}",
                "about:blank"]
        self._proc = subprocess.Popen(args, preexec_fn=fds, close_fds=False,  # noqa: PLW1509
                                      stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL)
        os.close(cmd_r)
        os.close(out_w)
        self._next = 0
        self._messages: queue.Queue[dict[str, Any] | None] = queue.Queue()
        self.events: list[dict[str, Any]] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        buf = b""
        with os.fdopen(self._out_r, "rb", buffering=0) as fh:
            while chunk := fh.read(1 << 16):
                buf += chunk
                *msgs, buf = buf.split(b"\0")
                for raw in msgs:
                    self._messages.put(json.loads(raw))
        self._messages.put(None)

    def send(self, method: str, params: dict[str, Any] | None = None,
             session: str | None = None) -> dict[str, Any]:
        """Send one command and wait for its answer (events meanwhile go to
        :attr:`events`)."""
        self._next += 1
        msg: dict[str, Any] = {"id": self._next, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._get()
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error'].get('message')}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method: str, session: str) -> dict[str, Any]:
        """Wait for the event ``method`` of ``session`` (earlier ones count)."""
        for i, ev in enumerate(self.events):
            if ev.get("method") == method and ev.get("sessionId") == session:
                return self.events.pop(i)
        while True:
            ev = self._get()
            if ev.get("method") == method and ev.get("sessionId") == session:
                return ev
            self.events.append(ev)

    def _get(self) -> dict[str, Any]:
        try:
            msg = self._messages.get(timeout=self.timeout)
        except queue.Empty:
            raise BrowserError(f"Chromium did not answer within {self.timeout:g} s") from None
        if msg is None:
            raise BrowserError(f"Chromium exited (status {self._proc.poll()})")
        return msg

    def close(self) -> None:
        """Stop Chromium (politely, then by its handle) and remove its profile."""
        try:
            os.write(self._cmd_w, json.dumps({"id": 0, "method": "Browser.close"}).encode()
                     + b"\0")
        except OSError:
            pass
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        os.close(self._cmd_w)
        shutil.rmtree(self._profile, ignore_errors=True)


@dataclass
class PageReport:
    """What one page showed: its problems, and what it links (for the crawl)."""

    path: Path
    problems: list[str] = field(default_factory=list)
    links: list[str] = field(default_factory=list)
    ids: set[str] = field(default_factory=set)
    images: int = 0
    math: int = 0


def _local(url: str) -> tuple[Path | None, str]:
    """``(path, fragment)`` of a ``file://`` URL (the fragment as written), ``(None, "")``
    for anything else."""
    parts = urlsplit(url)
    if parts.scheme != "file":
        return None, ""
    return Path(unquote(parts.path)), parts.fragment


def _has_anchor(ids: set[str], frag: str) -> bool:
    """The fragment names an element, as a browser looks it up: as written, then
    percent-decoded (nbconvert writes percent-encoded ids)."""
    return frag in ids or unquote(frag) in ids


def _console_problems(events: list[dict[str, Any]], session: str) -> list[str]:
    out = []
    for ev in events:
        if ev.get("sessionId") != session:
            continue
        method, p = ev.get("method"), ev.get("params", {})
        if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in p["args"])
            out.append(f"console {p['type']}: {text}")
        elif method == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            out.append("uncaught exception: "
                       + str(d.get("exception", {}).get("description") or d.get("text")))
        elif method == "Log.entryAdded" and p["entry"].get("level") == "error":
            e = p["entry"]
            out.append(f"console error ({e.get('source')}): {e.get('text')} {e.get('url', '')}")
        elif method == "Network.requestWillBeSent":
            url = p["request"]["url"]
            if urlsplit(url).scheme not in ("file", "data", "about", "blob"):
                out.append(f"requests a remote resource: {url}")
        elif method == "Network.loadingFailed" and not p.get("canceled"):
            out.append(f"failed to load a resource: {p.get('errorText')}")
    return out


def check_page(dt: DevTools, path: Path, screenshot: Path | None = None) -> PageReport:
    """Load ``path`` in a fresh tab and collect its problems."""
    rep = PageReport(path)
    target = dt.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = dt.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    try:
        for domain in ("Page", "Runtime", "Log", "Network"):
            dt.send(f"{domain}.enable", session=session)
        dt.send("Emulation.setDeviceMetricsOverride", {"width": WIDTH, "height": HEIGHT,
                "deviceScaleFactor": 1, "mobile": False}, session=session)
        nav = dt.send("Page.navigate", {"url": path.resolve().as_uri()}, session=session)
        if nav.get("errorText"):
            rep.problems.append(f"does not load: {nav['errorText']}")
            return rep
        dt.wait_event("Page.loadEventFired", session)
        res = dt.send("Runtime.evaluate", {"expression": PROBE, "awaitPromise": True,
                                           "returnByValue": True}, session=session)
        if "exceptionDetails" in res:
            rep.problems.append("the probe script failed: "
                                + str(res["exceptionDetails"].get("text")))
            return rep
        probe = res["result"]["value"]
        time.sleep(0.2)  # late console messages
        dt.send("Runtime.evaluate", {"expression": "0"}, session=session)  # flush events
        rep.problems += _console_problems(dt.events, session)
        rep.images, rep.math = len(probe["images"]), probe["math"]
        rep.ids = set(probe["ids"])
        rep.links = probe["links"]
        rep.problems += [f"broken image: {im['src']}" for im in probe["images"] if not im["ok"]]
        if probe["scrollWidth"] > probe["innerWidth"] + 1:
            rep.problems.append(f"wider than the window: {probe['scrollWidth']} px in a "
                                f"{probe['innerWidth']} px window")
        if probe["mathEmpty"]:
            rep.problems.append(f"{probe['mathEmpty']} of {probe['math']} <math> elements "
                                "have no width")
        if probe["flatFractions"]:
            rep.problems.append(f"MathML not laid out: {probe['flatFractions']} of "
                                f"{probe['fractions']} fractions are not stacked")
        if screenshot is not None:
            shot = dt.send("Page.captureScreenshot", {"format": "png",
                           "captureBeyondViewport": True}, session=session)
            screenshot.write_bytes(base64.b64decode(shot["data"]))
    finally:
        dt.send("Target.closeTarget", {"targetId": target})
        dt.events = [e for e in dt.events if e.get("sessionId") != session]
    return rep


def check_report(root: Path, binary: str, screenshots: Path | None = None
                 ) -> list[PageReport]:
    """Check ``root/index.html`` and every local HTML page reachable from it."""
    root = root.resolve()
    dt = DevTools(binary)
    reports: dict[Path, PageReport] = {}
    try:
        todo = [root / "index.html"]
        while todo:
            page = todo.pop(0)
            if page in reports:
                continue
            shot = None
            if screenshots is not None:
                shot = screenshots / (page.relative_to(root).as_posix().replace("/", "_")
                                      + ".png")
            rep = reports[page] = check_page(dt, page, shot)
            for url in rep.links:
                path, _ = _local(url)
                if path is not None and path.suffix == ".html" and path.is_file() \
                        and path.resolve().is_relative_to(root):
                    todo.append(path.resolve())
    finally:
        dt.close()
    for rep in reports.values():
        for url in rep.links:
            path, frag = _local(url)
            if path is None:
                continue
            if not path.exists():
                rep.problems.append(f"broken link: {url}")
            elif frag and path.suffix == ".html" and not _has_anchor(
                    reports.get(path.resolve(), PageReport(path, ids={frag})).ids, frag):
                rep.problems.append(f"link to a missing anchor: {url}")
    return list(reports.values())


def find_chromium(name: str | None = None) -> str | None:
    """The Chromium binary: ``name`` if given, else the first of :data:`CANDIDATES` on
    ``PATH``."""
    for cand in ([name] if name else CANDIDATES):
        if found := shutil.which(cand):
            return found
    return None


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m analysis.report.browser_check REPORT_DIR``."""
    ap = argparse.ArgumentParser(prog="python -m analysis.report.browser_check",
                                 description="Check a built report in headless Chromium.")
    ap.add_argument("report", type=Path, help="the report folder (holding index.html)")
    ap.add_argument("--chromium", help="the browser binary (default: chromium on PATH)")
    ap.add_argument("--screenshots", type=Path, help="write a full-page PNG per page here")
    args = ap.parse_args(argv)
    if not (args.report / "index.html").is_file():
        print(f"browser_check: no index.html in {str(args.report)!r}", file=sys.stderr)
        return 2
    binary = find_chromium(args.chromium)
    if binary is None:
        print("browser_check: Chromium not found (install the Debian package chromium, or "
              "pass --chromium)", file=sys.stderr)
        return 2
    if args.screenshots is not None:
        args.screenshots.mkdir(parents=True, exist_ok=True)
    try:
        reports = check_report(args.report, binary, args.screenshots)
    except (BrowserError, OSError) as exc:
        print(f"browser_check: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    bad = 0
    for rep in reports:
        rel = rep.path.relative_to(args.report.resolve()).as_posix()
        status = "ok" if not rep.problems else f"{len(rep.problems)} problem(s)"
        print(f"{rel}: {rep.images} images, {len(rep.links)} links, {rep.math} formulas: "
              f"{status}")
        for problem in rep.problems:
            print(f"  {rel}: {problem}")
        bad += bool(rep.problems)
    print(f"{len(reports)} page(s) checked in Chromium, {bad} with problems")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
