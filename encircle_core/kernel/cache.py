"""Keeping numba's on-disk cache of the kernels in step with their sources.

``@njit(cache=True)`` keys each compiled function on its own source file only: a kernel in
``period.py`` that inlines a function of ``control.py`` is loaded from the cache as it
was compiled, even after ``control.py`` changed (numba does not track dependencies across
files). So the package hashes all its sources at import and, when the hash differs from
the one stored beside the cache, removes the package's cached objects (``*.nbi``,
``*.nbc`` in its ``__pycache__``), which then recompile on first use.

Covered: numba's default cache location next to the sources. Not covered: a cache moved
elsewhere by ``NUMBA_CACHE_DIR`` or numba's user-wide fallback for a read-only checkout
(clear it by hand after editing the kernels there).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from encircle_core.io import write_atomic

STAMP = "numba-sources.sha256"


def sources_digest(package: Path) -> str:
    """SHA-256 over the package's ``*.py`` files (names and contents, sorted by name)."""
    h = hashlib.sha256()
    for path in sorted(package.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def refresh_cache(package: Path) -> bool:
    """Remove the cached kernels of ``package`` if its sources changed since they were
    cached; returns whether anything was removed or the stamp (re)written."""
    digest = sources_digest(package)
    cache = package / "__pycache__"
    stamp = cache / STAMP
    if stamp.is_file() and stamp.read_text() == digest:
        return False
    try:
        for path in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            path.unlink(missing_ok=True)
        write_atomic(stamp, lambda fh: fh.write(digest.encode()))
    except OSError:  # a read-only checkout: numba caches elsewhere (see the module notes)
        return False
    return True
