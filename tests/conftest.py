"""Shared fixtures."""

from __future__ import annotations

import os
import tempfile

# one BLAS thread per process: on 2 cores, threaded dense solves fight each other
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
# the claim-record cache of `encircle verify` (proofs/record_cache.py): a fresh one per
# session, so that the tests compute what they check
os.environ["ENCIRCLE_CACHE"] = tempfile.mkdtemp(prefix="encircle-test-cache-")

import numpy as np  # noqa: E402
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh seeded generator per test, so tests stay independent."""
    return np.random.default_rng(12345)
