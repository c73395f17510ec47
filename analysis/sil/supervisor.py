"""``encircle sil``'s own process: the world and the supervisor of the carriers' processes
(docs/architecture.md, "Software in the loop").

It listens on a free 127.0.0.1 port, starts one process per robot and one for the
cooperating target (each in its own session, so a signal to the command does not reach
them and they are killed by process group), waits until every process has heard every
other one, runs the lockstep loop (:class:`~analysis.sil.world.WorldModel`) and stops
them all, on success, on an error and on SIGTERM or SIGINT alike.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import encircle_core as ec
from analysis.sil import codec
from analysis.sil.agent_process import hello_payload, read_hello
from analysis.sil.transport import ALIVE_KEY, Mailbox, free_port, log, open_session, publisher
from analysis.sil.world import WorldModel

__all__ = ["run_sil", "supported", "Launch", "SilError"]

#: ``(carrier id, scenario file, port) -> argv`` of a carrier's process.
Launch = Callable[[int, Path, int], Sequence[str]]


class SilError(ec.ConfigError):
    """The SIL could not run (a process did not appear, the port could not be bound)."""


def _default_launch(cid: int, scenario_file: Path, port: int) -> list[str]:
    return [sys.executable, "-m", "analysis.sil.agent_process", "--scenario",
            str(scenario_file), "--carrier", str(cid), "--connect", str(port)]


def supported(scenario: ec.Scenario) -> list[str]:
    """What the SIL does not model in ``scenario`` (one line each; empty: it runs)."""
    out = []
    if not scenario.target.cooperating:
        out.append("a silent target (target.cooperating: false): the SIL runs the "
                   "cooperating target's carrier")
    if not scenario.radio.ideal:
        out.append("radio loss or delay: the SIL's radio is the middleware")
    if any(r.planner is not None for r in scenario.robots):
        out.append("robots with their own planner gains (robots[].planner): the SIL's "
                   "phase messages carry no gains")
    if scenario.reference_only:
        out.append("reference_only: the robots ride their references, no software runs")
    return out


class _Children:
    """The carriers' processes, each the leader of its own session."""

    def __init__(self) -> None:
        self.procs: dict[int, subprocess.Popen[bytes]] = {}

    def start(self, cid: int, argv: Sequence[str]) -> None:
        env = {**os.environ, "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1")}
        self.procs[cid] = subprocess.Popen(list(argv), env=env, start_new_session=True,
                                           stdin=subprocess.DEVNULL)

    def stop(self, grace: float = 5.0) -> None:
        """Wait ``grace`` seconds for every process to exit, then kill its group."""
        import time

        end = time.monotonic() + grace
        for proc in self.procs.values():
            try:
                proc.wait(timeout=max(0.0, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for proc in self.procs.values():
            for sig in (signal.SIGTERM, signal.SIGKILL):
                if proc.poll() is not None:
                    break
                try:
                    os.killpg(proc.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    proc.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    continue
            try:  # the group's other members, if any outlived their leader
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


def _on_sigterm(*_: Any) -> None:
    raise SystemExit(143)


def run_sil(scenario: ec.Scenario, *, speed: float | None = None,
            start_timeout: float = 120.0, step_timeout: float = 30.0,
            launch: Launch | None = None) -> ec.Run:
    """Run ``scenario`` with every carrier's software in its own process.

    Parameters
    ----------
    scenario
        The scenario as run (its duration and seed set).
    speed
        None: lockstep. Else real time sped up ``speed`` times: the world steps every
        ``dt / speed`` seconds of wall clock and applies the newest command it holds
        from each robot (``run.metrics["sil"]`` counts the late ones).
    start_timeout
        Seconds to wait for every process to appear and hear every other one.
    step_timeout
        Seconds to wait for a robot's report of a step; a robot that misses it, or whose
        process is gone, is removed at the next step (a kidnap for the others).
    launch
        The argv of a carrier's process (the default runs
        :mod:`analysis.sil.agent_process` with this interpreter).

    Raises
    ------
    SilError
        When the port cannot be bound or a process does not appear in time (one line).
    """
    if problems := supported(scenario):
        raise ec.ConfigError("\n".join(f"sil does not model {p}" for p in problems))
    launch = launch or _default_launch
    world = WorldModel(scenario)
    port = free_port()
    try:
        session = open_session(port, None)
    except Exception as exc:  # zenoh raises its own error type for a bind failure
        raise SilError(f"cannot listen on 127.0.0.1:{port}: {exc}") from None
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    children = _Children()
    box = Mailbox()
    work = Path(tempfile.mkdtemp(prefix="encircle-sil-"))
    try:
        subs = box.subscribe(session, [f"{codec.HELLO_KEY}/*", "*/agent_state"])
        token = session.liveliness().declare_token(f"{ALIVE_KEY}/world")
        scenario_file = work / "scenario.json"
        scenario_file.write_text(json.dumps({"scenario": scenario.model_dump(mode="json"),
                                             "speed": speed}))
        carriers = [*world.ids, ec.TARGET]
        for cid in carriers:
            children.start(cid, launch(cid, scenario_file, port))
        _barrier(session, box, [codec.carrier_name(c) for c in carriers], children,
                 start_timeout)
        if speed is None:
            _lockstep(session, box, world, step_timeout)
        else:
            late = _real_time(session, box, world, scenario.dt / speed)
        del subs
        token.undeclare()
        run = world.run()
        if speed is not None:
            run.metrics["sil"] = {"speed": speed, **late}
        return run
    finally:
        children.stop()
        session.close()
        signal.signal(signal.SIGTERM, previous)
        for f in work.iterdir():
            f.unlink()
        work.rmdir()


def _barrier(session: Any, box: Mailbox, names: list[str], children: _Children,
             timeout: float) -> None:
    """Say hello until every process has heard every other one and the world."""
    heard: dict[str, set[str]] = {}
    hello = publisher(session, f"{codec.HELLO_KEY}/world")

    def handle(key_expr: str, data: bytes | None) -> None:
        if data is not None and key_expr.startswith(codec.HELLO_KEY + "/"):
            try:
                name, got = read_hello(data)
            except codec.WireError as exc:
                log("world", f"ignored a message on {key_expr}: {exc}")
                return
            heard[name] = got

    def ready() -> bool:
        return all(_ready_of(n, heard, names) for n in names)

    import time

    end = time.monotonic() + timeout
    while not ready():
        for cid, proc in children.procs.items():
            if proc.poll() is not None:
                raise SilError(f"{codec.carrier_name(cid)}'s process exited with status "
                               f"{proc.returncode} before the run started")
        if time.monotonic() > end:
            missing = [n for n in names if n not in heard]
            if missing:
                raise SilError(f"no hello within {timeout:g} s from {', '.join(missing)}")
            deaf = [n for n in names if not _ready_of(n, heard, names)]
            raise SilError(f"within {timeout:g} s, not every process heard every other: "
                           f"{', '.join(deaf)}")
        hello.put(hello_payload("world", set(heard)))
        box.until(ready, handle, 0.2)


def _ready_of(name: str, heard: dict[str, set[str]], names: list[str]) -> bool:
    """Whether ``name`` has heard every other process and the world."""
    return set(names) - {name} | {"world"} <= heard.get(name, set())


def _report_handler(world: WorldModel, keep: Callable[[codec.AgentReport], None]
                    ) -> Callable[[str, bytes | None], None]:
    """What the world does with a delivery: a robot's process gone is a loss, a report is
    kept (``keep``), a report it cannot read is logged and ignored."""

    def handle(key_expr: str, data: bytes | None) -> None:
        if data is None:
            if key_expr.startswith("robot_"):
                log("world", f"{key_expr}'s process is gone: a kidnap for the others")
                world.lose(codec.id_of_key(key_expr))
            return
        if key_expr.startswith(codec.HELLO_KEY + "/robot_"):
            _readmit(world, key_expr, data)
            return
        if not key_expr.endswith("/agent_state"):
            return
        try:
            keep(codec.decode_report(data, key_expr))
        except codec.WireError as exc:
            log("world", f"ignored a message on {key_expr}: {exc}")

    return handle


def _readmit(world: WorldModel, key_expr: str, data: bytes) -> None:
    """A hello from a removed robot's new process: it rejoins once it hears every carrier
    taking part (their messages reach it)."""
    try:
        name, heard = read_hello(data)
        rid = codec.id_of_key(name)
    except codec.WireError as exc:
        log("world", f"ignored a message on {key_expr}: {exc}")
        return
    if rid not in world.removed or rid in world.back:
        return
    needed = {codec.carrier_name(c) for c in world.carriers if c != rid}
    if needed <= heard:
        log("world", f"{name}'s software is back: it rejoins")
        world.restarted(rid)


def _publish(session: Any, pubs: dict[str, Any], messages: list[tuple[str, bytes]]) -> None:
    """Publish ``messages`` in order, declaring a publisher per key once."""
    for key_expr, data in messages:
        if key_expr not in pubs:
            pubs[key_expr] = publisher(session, key_expr)
        pubs[key_expr].put(data)


def _lockstep(session: Any, box: Mailbox, world: WorldModel, step_timeout: float) -> None:
    """The world's steps: publish, wait for the robots' reports, record and move."""
    pubs: dict[str, Any] = {}
    reports: dict[int, codec.AgentReport] = {}
    k = 0

    def keep(rep: codec.AgentReport) -> None:
        if rep.step == k:
            reports[rep.robot] = rep

    handle = _report_handler(world, keep)

    for k in range(world.steps + 1):
        clock, messages = world.begin(k)
        reports.clear()
        _publish(session, pubs, messages)
        want = set(clock.active)
        done = box.until(lambda want=want: all(
            r in reports or codec.carrier_name(r) not in box.alive for r in want),
            handle, step_timeout)
        for r in sorted(want - set(reports)):
            why = "its process is gone" if codec.carrier_name(r) not in box.alive else \
                f"no report within {step_timeout:g} s" if not done else "no report"
            log("world", f"step {k}: robot {r} is removed ({why})")
            world.lose(r)
        world.finish(k, reports)
    stop = codec.StepClock(world.steps + 1, (), True)
    pubs[codec.STEP_KEY].put(codec.encode_step(stop, world.dt_ns))


def _real_time(session: Any, box: Mailbox, world: WorldModel, period: float
               ) -> dict[str, Any]:
    """The world's steps every ``period`` s of wall clock: publish, collect the reports
    that arrive in time, apply the newest command held from each robot (a robot that has
    reported nothing yet stands still), record and move. Returns how many steps each
    robot's report came late and how many steps the world itself overran."""
    import time

    pubs: dict[str, Any] = {}
    newest: dict[int, codec.AgentReport] = {}
    late: dict[int, int] = {}
    k, overruns = 0, 0

    def keep(rep: codec.AgentReport) -> None:
        if rep.robot not in newest or newest[rep.robot].step <= rep.step:
            newest[rep.robot] = rep

    handle = _report_handler(world, keep)

    start = time.monotonic()
    for k in range(world.steps + 1):
        clock, messages = world.begin(k)
        _publish(session, pubs, messages)
        deadline = start + (k + 1) * period
        want = set(clock.active)
        box.until(lambda want=want, k=k: all(
            r in newest and newest[r].step == k for r in want),
            handle, max(0.0, deadline - time.monotonic()))
        left = deadline - time.monotonic()
        if left > 0:
            time.sleep(left)
        elif -left > period:
            overruns += 1
        for r in want:
            if r not in newest or newest[r].step != k:
                late[r] = late.get(r, 0) + 1
        world.finish(k, {r: newest[r] for r in want if r in newest})
    stop = codec.StepClock(world.steps + 1, (), True)
    pubs[codec.STEP_KEY].put(codec.encode_step(stop, world.dt_ns))
    return {"late_reports": {str(r): n for r, n in sorted(late.items())},
            "world_overruns": overruns, "steps": world.steps + 1}
