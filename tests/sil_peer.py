"""A test's Zenoh peer for the SIL tests, run as a script: ``listen PORT`` or ``connect
PORT NAME``; publishes its name on ``probe/<name>`` and prints the names it heard."""

from __future__ import annotations

import sys
import time

from analysis.sil.transport import open_session, publisher


def main() -> None:
    role, port = sys.argv[1], int(sys.argv[2])
    name = "world" if role == "listen" else sys.argv[3]
    session = open_session(port, None) if role == "listen" else open_session(None, port)
    heard: set[str] = set()
    sub = session.declare_subscriber("probe/*", lambda s: heard.add(str(s.key_expr)[6:]))
    pub = publisher(session, f"probe/{name}")
    end = time.monotonic() + 8.0
    linger = None
    while time.monotonic() < (end if linger is None else min(end, linger)):
        pub.put(name.encode())  # keep talking a while after hearing all, for the others
        if linger is None and len(heard) >= 3:
            linger = time.monotonic() + 2.0
        time.sleep(0.1)
    print(" ".join(sorted(heard)), flush=True)
    del sub
    session.close()


if __name__ == "__main__":
    main()
