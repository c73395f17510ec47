"""On-disk cache of claim records: a check's record is reused only for the very same code.

A claim's record (verdict, evidence, mutants) is a deterministic function of the code that
computes it and of the libraries it calls. The key of a cached record is the SHA-256 of
    * every file of the packages the checks can reach (``proofs``, ``encircle_core``,
      ``analysis`` by default: the claim modules, the simulator, the scenario files),
      path and bytes;
    * the versions of Python and of the numerical libraries (numpy, scipy, sympy, cvxpy,
      clarabel, scs, numba, casadi, control);
    * the claim id and whether its mutants ran.
Any edit anywhere in those packages, or another library version, is another key: the
record is computed afresh. Records are stored before dependency capping
(:func:`proofs.registry.cap_verdicts` runs on every call), one JSON file per key, written
atomically. A cache hit is marked in the record (``"cached": true``) and counted by the
callers; ``encircle verify --no-cache`` ignores the cache.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import platform
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "RecordCache", "code_digest", "default_root", "jsonable"]

PACKAGES = ("proofs", "encircle_core", "analysis")
_LIBS = ("numpy", "scipy", "sympy", "cvxpy", "clarabel", "scs", "numba", "casadi", "control")


def default_root() -> Path:
    """``$ENCIRCLE_CACHE`` if set, else ``~/.cache/encircle``."""
    env = os.environ.get("ENCIRCLE_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "encircle"


def code_digest(packages: tuple[str, ...] = PACKAGES) -> str:
    """SHA-256 over every file (path and bytes) of the imported ``packages``' folders,
    ``__pycache__`` excluded."""
    import importlib

    h = hashlib.sha256()
    for name in packages:
        root = Path(importlib.import_module(name).__file__).parent
        for path in sorted(p for p in root.rglob("*") if p.is_file()
                           and "__pycache__" not in p.parts):
            h.update(str(path.relative_to(root.parent)).encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version(), "implementation": sys.implementation.name}
    for lib in _LIBS:
        try:
            out[lib] = importlib.metadata.version(lib)
        except importlib.metadata.PackageNotFoundError:
            out[lib] = "absent"
    return out


def jsonable(obj: Any) -> Any:
    """Plain JSON values: numpy scalars/arrays unwrapped, non-finite floats and other objects
    (sympy expressions) as strings, so the claims file is always valid JSON."""
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, bool) or obj is None or isinstance(obj, str | int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else str(obj)
    return str(obj)


class RecordCache:
    """Claim records under ``root/claims``, keyed by the code and libraries (see above).

    Parameters
    ----------
    root
        The cache folder (:func:`default_root` by default).
    packages
        The packages whose files enter the key.
    """

    def __init__(self, root: str | Path | None = None,
                 packages: tuple[str, ...] = PACKAGES) -> None:
        self.dir = (default_root() if root is None else Path(root)) / "claims"
        self._base = json.dumps({"code": code_digest(packages), "libs": _versions()},
                                sort_keys=True)
        self.hits = 0

    def key(self, claim_id: str, mutants: bool) -> str:
        """The key of ``claim_id``'s record (with or without its mutants)."""
        text = f"{self._base}\0{claim_id}\0{int(mutants)}"
        return hashlib.sha256(text.encode()).hexdigest()

    def get(self, claim_id: str, mutants: bool) -> dict[str, Any] | None:
        """The cached record, marked ``cached``, or None."""
        path = self.dir / f"{self.key(claim_id, mutants)}.json"
        try:
            rec = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        if rec.get("id") != claim_id or (mutants and "mutants" not in rec):
            return None
        rec["cached"] = True
        self.hits += 1
        return rec

    def put(self, record: dict[str, Any], mutants: bool) -> None:
        """Store ``record`` (a crashed check is not stored: it is run again next time)."""
        if record.get("status") != "ok":
            return
        self.dir.mkdir(parents=True, exist_ok=True)
        path = self.dir / f"{self.key(record['id'], mutants)}.json"
        text = json.dumps(jsonable({k: v for k, v in record.items() if k != "cached"}))
        fd, tmp = tempfile.mkstemp(dir=self.dir, suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
