"""Lyapunov certificates for the planner (Appendix error dynamics), the DFL tracker, the
sampled-data planner and its noise gain. Independent of ``encircle_core``.

Modules: :mod:`.ring` (circulants, Fourier basis, ``A``), :mod:`.sdp` (full and
symmetry-reduced SDPs), :mod:`.alln` (one polynomial family for every ``n``),
:mod:`.check` (numpy and exact rational re-checks), :mod:`.exact` (exact proof of the
all-n family), :mod:`.sampled` (discrete-time certificates), :mod:`.tracker` (DFL and the
cascade), :mod:`.l2gain` (bounded-real lemma) and :mod:`.pyctrl` (python-control
cross-checks).
"""

from proofs.lyapunov.ring import Gains

METHODS = ("full", "reduced", "all-n")


def certify(version: int, n: int, gains: Gains, method: str):
    """Certificate for one version, ``n`` and method (``full``, ``reduced``, ``all-n``)."""
    from proofs.lyapunov import alln, sdp

    if method == "full":
        return sdp.full_certificate(version, n, gains)
    if method == "reduced":
        return sdp.reduced_certificate(version, n, gains)
    if method == "all-n":
        return alln.instantiate(alln.family(version, gains), n)
    raise ValueError(f"method must be one of {METHODS}, not {method!r}")


__all__ = ["Gains", "METHODS", "certify"]
