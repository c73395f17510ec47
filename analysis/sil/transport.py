"""Zenoh sessions of the SIL: peer mode on 127.0.0.1, no router, no multicast scouting
(docs/architecture.md, "Software in the loop"). The world listens on a free port chosen at
start; every other process connects to it and listens on a port of its own, and gossip
scouting through the world's link lets the peers find and connect to each other (the world,
a peer, does not forward their traffic: measured, without gossip two agents connected
only to it do not hear each other). Publishers block rather than drop when a queue is
full, so lockstep loses nothing.
"""

from __future__ import annotations

import json
import queue
import socket
import sys
import time
from collections.abc import Callable
from typing import Any

__all__ = ["free_port", "open_session", "Mailbox", "log", "ALIVE_KEY"]

ALIVE_KEY = "encircle/alive"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def open_session(listen_port: int | None, connect_port: int | None) -> Any:
    """A peer session listening on ``127.0.0.1:listen_port`` (any free port when None)
    and connecting to ``127.0.0.1:connect_port`` (none when None)."""
    import zenoh

    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "true")
    conf.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{listen_port or 0}"]))
    if connect_port is not None:
        conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{connect_port}"]))
        conf.insert_json5("connect/timeout_ms", "10000")
    return zenoh.open(conf)


def publisher(session: Any, key_expr: str) -> Any:
    """A reliable publisher that blocks instead of dropping."""
    import zenoh

    return session.declare_publisher(key_expr, congestion_control=zenoh.CongestionControl.BLOCK,
                                     reliability=zenoh.Reliability.RELIABLE)


class Mailbox:
    """What the subscriptions deliver, queued for the main thread: ``(key, payload)`` of
    samples, and ``(name, None)`` when a process's liveliness token goes away."""

    def __init__(self) -> None:
        self.queue: queue.Queue[tuple[str, bytes | None]] = queue.Queue()
        self.alive: set[str] = set()

    def sample(self, sample: Any) -> None:
        self.queue.put((str(sample.key_expr), sample.payload.to_bytes()))

    def liveliness(self, sample: Any) -> None:
        import zenoh

        name = str(sample.key_expr).rsplit("/", 1)[-1]
        if sample.kind == zenoh.SampleKind.PUT:
            self.alive.add(name)
        else:
            self.alive.discard(name)
            self.queue.put((name, None))

    def subscribe(self, session: Any, key_exprs: list[str]) -> list[Any]:
        """Subscribe to ``key_exprs`` and to every process's liveliness."""
        subs = [session.declare_subscriber(k, self.sample) for k in key_exprs]
        subs.append(session.liveliness().declare_subscriber(f"{ALIVE_KEY}/*", self.liveliness,
                                                            history=True))
        return subs

    def until(self, done: Callable[[], bool], handle: Callable[[str, bytes | None], None],
              timeout: float) -> bool:
        """Handle deliveries until ``done()`` or ``timeout`` seconds (what is already
        queued is handled in any case); whether done."""
        end = time.monotonic() + timeout
        while not done():
            left = end - time.monotonic()
            if left <= 0:
                while not done():
                    try:
                        handle(*self.queue.get_nowait())
                    except queue.Empty:
                        return False
                return True
            try:
                key_expr, data = self.queue.get(timeout=min(left, 0.5))
            except queue.Empty:
                continue
            handle(key_expr, data)
        return True


def log(who: str, text: str) -> None:
    """One line on stderr: ``encircle sil: <who>: <text>``."""
    print(f"encircle sil: {who}: {text}", file=sys.stderr, flush=True)
