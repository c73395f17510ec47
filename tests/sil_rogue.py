"""A rogue Zenoh peer for the SIL tests: ``python sil_rogue.py PORT SECONDS`` publishes
malformed payloads on the radio's and the world's keys ten times a second, and at every
step of the world a phase and a broadcast of that step claiming robot 3's id on robot 2's
keys (a phase far from robot 3's, which would move the ring were it believed)."""

from __future__ import annotations

import sys
import time

from analysis.sil import codec
from analysis.sil.transport import open_session, publisher
from encircle_core.sim.agent_control import PhaseMessage
from encircle_core.sim.robot_agent import Broadcast


def main() -> None:
    port, seconds = int(sys.argv[1]), float(sys.argv[2])
    session = open_session(None, port)
    dt_ns = 50_000_000
    impostor = Broadcast(3, 0, None, 0, (), None)
    sends = [
        ("robot_1/radio/broadcast", b"\x00\x01\x00\x00not a broadcast"),
        ("robot_2/radio/phase", codec.encode_phase(0, dt_ns, 3, PhaseMessage(3, 1.0, 0.0, 0.0))),
        ("robot_2/radio/broadcast", codec.encode_broadcast(0, dt_ns, impostor)),
        ("robot_1/agent_state", b"garbage"),
        ("robot_3/scan", b"\x00\x01\x00\x00\x00"),
        (codec.STEP_KEY, b"\x07"),
    ]
    pubs = [(publisher(session, k), data) for k, data in sends]
    phase, radio = publisher(session, "robot_2/radio/phase"), \
        publisher(session, "robot_2/radio/broadcast")

    def impersonate(sample) -> None:
        try:
            k = codec.decode_step(sample.payload.to_bytes()).step
        except codec.WireError:
            return
        phase.put(codec.encode_phase(k, dt_ns, 3, PhaseMessage(3, 2.0, 0.5, 0.0)))
        radio.put(codec.encode_broadcast(k, dt_ns, impostor))

    sub = session.declare_subscriber(codec.STEP_KEY, impersonate)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for pub, data in pubs:
            pub.put(data)
        time.sleep(0.1)
    del sub
    session.close()


if __name__ == "__main__":
    main()
