"""Lyapunov certificates of the Appendix error dynamics over team sizes and methods
(notebook ``03-certificates``), each re-checked independently of its solver.

Choices: the full method stops at ``full_max_n`` (one dense SDP of size ``n - 1``, or
``2(n - 1)`` for Version 3, grows as ``n^3`` per interior-point step); the reduced method
solves one block per frequency; the all-n family is computed once per version and gains
(:func:`proofs.lyapunov.alln.family`) and instantiated at every ``n``, its ``seconds``
counting the instantiation only (the family's own time is reported apart). A certificate
is re-checked with :func:`proofs.lyapunov.check.check_dense` when its dense ``P`` exists,
else with :func:`proofs.lyapunov.check.check_blocks`.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any

from proofs.lyapunov import alln, check, ring, sdp

__all__ = ["certificate_rows"]


def _checked(cert: sdp.Certificate, version: int, n: int, gains: ring.Gains) -> bool:
    if cert.P is not None and cert.A is not None:
        return bool(check.check_dense(cert.A, cert.P, cert.alpha, version, n)["ok"])
    return bool(check.check_blocks(cert.A_blocks, cert.P_blocks, cert.alpha, version, n,
                                   gains)["ok"])


def certificate_rows(version: int, ns: Iterable[int], gains: ring.Gains, *,
                     methods: Iterable[str] = ("full", "reduced", "all-n"),
                     full_max_n: int = 40) -> dict[str, Any]:
    """Certificates for every ``n`` of ``ns`` and method.

    Returns
    -------
    dict
        ``rows``: one dict per certificate (``method``, ``n``, ``alpha``, ``exact``,
        ``ratio``, ``seconds``, ``checked``); ``family_seconds``: the time of the all-n
        family (``None`` when not asked for).
    """
    ns = sorted(set(int(n) for n in ns))
    methods = list(methods)
    rows = []
    fam = None
    fam_seconds = None
    if "all-n" in methods:
        t0 = time.perf_counter()
        fam = alln.family(version, gains)
        fam_seconds = time.perf_counter() - t0
    for method in methods:
        for n in ns:
            if method == "full" and n > full_max_n:
                continue
            t0 = time.perf_counter()
            if method == "full":
                cert = sdp.full_certificate(version, n, gains)
            elif method == "reduced":
                cert = sdp.reduced_certificate(version, n, gains)
            elif method == "all-n":
                cert = alln.instantiate(fam, n)
            else:
                raise ValueError(f"method must be full, reduced or all-n, not {method!r}")
            seconds = time.perf_counter() - t0
            rows.append({"method": method, "n": n, "alpha": cert.alpha, "exact": cert.exact,
                         "ratio": cert.ratio, "seconds": seconds,
                         "checked": _checked(cert, version, n, gains)})
    return {"rows": rows, "family_seconds": fam_seconds}
