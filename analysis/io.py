"""Atomic file writing (re-exported from :mod:`encircle_core.io`)."""

from encircle_core.io import write_atomic, write_json_atomic

__all__ = ["write_atomic", "write_json_atomic"]
