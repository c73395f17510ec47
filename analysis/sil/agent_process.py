"""One carrier's process of ``encircle sil``: a robot's agent, or the cooperating target's
carrier, on the world's lockstep clock (docs/architecture.md, "Software in the loop").

``python -m analysis.sil.agent_process --scenario FILE.json --carrier ID --connect PORT``
(ID -1: the target; the file holds the scenario and the speed, None in lockstep). It
subscribes to its scan and odometry, to every radio key and to the step; says hello until
the world's first step; then per step: sense and broadcast, wait for the broadcasts of
everyone taking part (or their process gone), plan and send its phase, wait for the
phases, act, send ``cmd_vel`` and its telemetry. In real time each wait ends at its share
of the step's wall-clock period at the latest, and the robot plans and acts on the newest
message it holds from each teammate of that step or before (a robot behind the world
does not use a message of a step it has not reached). A payload it cannot
read, or that claims another sender than its key's, is logged and ignored. It exits at
the world's stop, or when the world is gone (its parent dies: the kernel sends it
SIGTERM).
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["main", "hello_payload", "read_hello", "Held"]

#: Longest wait [s] for a teammate's message within a step before going on without it.
PEER_WAIT = 30.0
#: Longest wait [s] for the world's next step before concluding that the world is gone.
WORLD_WAIT = 120.0


def _die_with_parent() -> None:
    """Ask the kernel for SIGTERM when the parent (the world) exits (Linux)."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        return


def hello_payload(name: str, heard: set[str]) -> bytes:
    """``std_msgs/msg/String``: JSON of who says hello and whom it has heard."""
    from analysis.ros import messages as ros
    from analysis.sil import codec

    text = json.dumps({"name": name, "heard": sorted(heard)})
    return bytes(codec.typestore().serialize_cdr(ros.text(text), ros.STRING))


def read_hello(data: bytes) -> tuple[str, set[str]]:
    """The name and the names heard of a hello (:class:`~analysis.sil.codec.WireError` if
    it is not one)."""
    from analysis.ros import messages as ros
    from analysis.sil import codec

    try:
        got = json.loads(codec.typestore().deserialize_cdr(data, ros.STRING).data)
        return str(got["name"]), {str(n) for n in got["heard"]}
    except Exception as exc:  # any malformed hello is a wire error
        raise codec.WireError(f"not a hello: {type(exc).__name__}") from None


class Held:
    """Each sender's messages by step: for step ``k`` a robot takes the sender's message
    of step ``k`` exactly (lockstep) or the newest of step ``k`` or before (real time).

    A robot behind the world still processes its steps in order; a teammate's message of
    a later step refers to a scan the robot has not read yet (it has no detections of its
    own at that scan to register against), so it is not the one to use for step ``k``.
    """

    def __init__(self) -> None:
        self.by_sender: dict[int, dict[int, Any]] = {}

    def keep(self, k: int, sender: int, msg: Any) -> None:
        """Hold ``sender``'s message of step ``k`` (a later one of the same step replaces
        it)."""
        self.by_sender.setdefault(sender, {})[k] = msg

    def of_step(self, k: int) -> dict[int, Any]:
        """The messages of step ``k``, by sender."""
        return {c: steps[k] for c, steps in self.by_sender.items() if k in steps}

    def newest_until(self, k: int) -> dict[int, Any]:
        """Each sender's newest message of step ``k`` or before."""
        out = {}
        for c, steps in self.by_sender.items():
            s = max((s for s in steps if s <= k), default=None)
            if s is not None:
                out[c] = steps[s]
        return out

    def forget_before(self, k: int) -> None:
        """Drop what no step from ``k`` on can use: a sender's messages before ``k``
        except the newest of them."""
        for steps in self.by_sender.values():
            older = [s for s in steps if s < k]
            for s in sorted(older)[:-1]:
                del steps[s]


class _Buffers:
    """What the subscriptions delivered, by step."""

    def __init__(self) -> None:
        self.clocks: dict[int, Any] = {}
        self.scans: dict[int, Any] = {}
        self.odometry: dict[int, tuple[float, ...]] = {}
        self.broadcasts = Held()
        self.phases = Held()
        self.heard: set[str] = set()

    def forget_before(self, k: int) -> None:
        for d in (self.scans, self.odometry):
            for s in [s for s in d if s < k]:
                del d[s]
        self.broadcasts.forget_before(k)
        self.phases.forget_before(k)


def main(argv: list[str] | None = None) -> int:
    _die_with_parent()
    p = argparse.ArgumentParser(prog="analysis.sil.agent_process")
    p.add_argument("--scenario", required=True)
    p.add_argument("--carrier", type=int, required=True)
    p.add_argument("--connect", type=int, required=True)
    args = p.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    import encircle_core as ec
    from analysis.sil import codec
    from analysis.sil.nodes import CarrierNode
    from analysis.sil.transport import ALIVE_KEY, Mailbox, log, open_session, publisher
    from encircle_core.sim.agent import scan_steps
    from encircle_core.sim.scenario import scenario_from_dict
    from encircle_core.sim.sensing_config import agent_params

    setup = json.loads(Path(args.scenario).read_text())
    sc = scenario_from_dict(setup["scenario"])
    period = None if setup.get("speed") is None else sc.dt / float(setup["speed"])
    cid, me = args.carrier, codec.carrier_name(args.carrier)
    node = CarrierNode(sc, cid)
    dt_ns, beams = node.dt_ns, agent_params(sc.localization).laser.n_beams
    every = scan_steps(agent_params(sc.localization), sc.dt)
    session = open_session(None, args.connect)
    box, buf = Mailbox(), _Buffers()
    keep = box.subscribe(session, [codec.STEP_KEY, codec.key(cid, "scan"),
                                   codec.key(cid, "odom"), "*/radio/broadcast", "*/radio/phase",
                                   f"{codec.HELLO_KEY}/*"])
    pub = {name: publisher(session, codec.key(cid, name))
           for name in ("radio/broadcast", "radio/phase", "cmd_vel", "agent_state")}
    hello = publisher(session, f"{codec.HELLO_KEY}/{me}")
    token = session.liveliness().declare_token(f"{ALIVE_KEY}/{me}")

    def handle(key_expr: str, data: bytes | None) -> None:
        if data is None:
            return
        try:
            if key_expr == codec.STEP_KEY:
                clock = codec.decode_step(data)
                buf.clocks[clock.step] = clock
            elif key_expr.startswith(codec.HELLO_KEY + "/"):
                buf.heard.add(read_hello(data)[0])
            elif key_expr.endswith("/scan"):
                k, ranges = codec.decode_scan(data, dt_ns, beams)
                buf.scans[k] = ranges
            elif key_expr.endswith("/odom"):
                k, reading = codec.decode_odometry(data, dt_ns, sc.dt)
                buf.odometry[k] = reading
            elif key_expr.endswith("/radio/broadcast"):
                k, b = codec.decode_broadcast(data, key_expr)
                buf.heard.add(codec.carrier_name(b.sender))
                buf.broadcasts.keep(k, b.sender, b)
            elif key_expr.endswith("/radio/phase"):
                k, sender, phase = codec.decode_phase(data, key_expr)
                buf.phases.keep(k, sender, phase)
        except codec.WireError as exc:
            log(me, f"ignored a message on {key_expr}: {exc}")

    def gone(c: int) -> bool:
        return codec.carrier_name(c) not in box.alive

    try:
        # hello until the world's steps take this carrier in (a restarted robot's process
        # sees steps it is not part of until the world readmits it)
        said = 0.0
        while not any(c.stop or cid == ec.TARGET or cid in c.active
                      for c in buf.clocks.values()):
            if time.monotonic() - said >= 0.2:
                hello.put(hello_payload(me, buf.heard))
                said = time.monotonic()
            box.until(lambda: bool(buf.clocks), handle, 0.2)
            for s in [s for s, c in buf.clocks.items() if not c.stop and cid not in c.active
                      and cid != ec.TARGET]:
                del buf.clocks[s]
        k = min(buf.clocks)
        while True:
            if not box.until(lambda k=k: k in buf.clocks, handle, WORLD_WAIT):
                log(me, f"no step {k} from the world within {WORLD_WAIT:g} s; exiting")
                return 1
            clock = buf.clocks.pop(k)
            if clock.stop:
                return 0
            wait = _Waits(period)
            if node.tick(clock):
                want_scan, want_odom = k % every == 0, node.expects_odometry(k)
                box.until(lambda k=k, s=want_scan, o=want_odom: (not s or k in buf.scans)
                          and (not o or k in buf.odometry), handle, wait(0.25))
                pub["radio/broadcast"].put(node.sense(k, buf.scans.get(k),
                                                      buf.odometry.get(k)))
                if cid != ec.TARGET:
                    _robot_rounds(k, clock, node, buf, box, pub, handle, gone, wait)
            buf.forget_before(k + 1)
            k += 1
    finally:
        token.undeclare()
        del keep
        session.close()


class _Waits:
    """How long a round may wait: :data:`PEER_WAIT` in lockstep; in real time, until a
    share of the step's wall-clock ``period`` after the step arrived."""

    def __init__(self, period: float | None) -> None:
        self.period = period
        self.start = time.monotonic()

    def __call__(self, share: float) -> float:
        if self.period is None:
            return PEER_WAIT
        return max(0.0, self.start + share * self.period - time.monotonic())

    @property
    def lockstep(self) -> bool:
        return self.period is None


def _robot_rounds(k: int, clock: Any, node: Any, buf: _Buffers, box: Any, pub: dict[str, Any],
                  handle: Any, gone: Any, wait: _Waits) -> None:
    """Rounds 2 and 3 of a robot's step: plan on the broadcasts, act on the phases (this
    step's in lockstep; in real time each teammate's newest of this step or before, as
    :class:`Held` gives)."""
    import encircle_core as ec

    others = [c for c in [*clock.active, ec.TARGET] if c != node.cid]
    inbox_of = buf.broadcasts.of_step if wait.lockstep else buf.broadcasts.newest_until
    box.until(lambda: all(c in buf.broadcasts.of_step(k) or gone(c) for c in others),
              handle, wait(0.5))
    inbox = inbox_of(k)
    pub["radio/phase"].put(node.plan(k, [inbox[c] for c in others if c in inbox]))
    peers = [r for r in clock.active if r != node.cid]
    phases_of = buf.phases.of_step if wait.lockstep else buf.phases.newest_until
    box.until(lambda: all(r in buf.phases.of_step(k) or gone(r) for r in peers),
              handle, wait(0.75))
    phases = phases_of(k)
    twist, report = node.act(k, {r: phases[r] for r in peers if r in phases})
    pub["cmd_vel"].put(twist)
    pub["agent_state"].put(report)


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    sys.exit(main())
