"""Shared fixtures, and the Hypothesis profiles.

Profiles: ``ci`` (derandomized, no example database, no deadline, the failing example's
blob printed, so that a CI run is the same run every time) and ``dev`` (Hypothesis' defaults: random
examples, the failures remembered in ``.hypothesis/``). ``HYPOTHESIS_PROFILE`` chooses one;
without it CI (``CI`` set, as CI sets it) runs ``ci`` and a developer ``dev``.
"""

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
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# both from Hypothesis' defaults, not from whichever profile it loaded by itself (it loads
# its own "ci" when it sees a CI variable); no deadline in CI, where the cores are shared
_DEFAULT = settings.get_profile("default")
settings.register_profile("ci", parent=_DEFAULT, derandomize=True, database=None,
                          print_blob=True, deadline=None)
settings.register_profile("dev", parent=_DEFAULT)


def hypothesis_profile(environ: dict[str, str]) -> str:
    """The profile to load: ``HYPOTHESIS_PROFILE`` if set, else ``ci`` under CI (``CI`` set
    to anything but empty, ``0`` or ``false``), else ``dev``."""
    chosen = environ.get("HYPOTHESIS_PROFILE", "").strip()
    if chosen:
        return chosen
    in_ci = environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")
    return "ci" if in_ci else "dev"


settings.load_profile(hypothesis_profile(dict(os.environ)))


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh seeded generator per test, so tests stay independent."""
    return np.random.default_rng(12345)
