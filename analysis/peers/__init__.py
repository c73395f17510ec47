"""Peer simulators driven by our robots' on-board software (docs/architecture.md, "Peer
simulator (IR-SIM)")."""
