"""Certificate tables of analysis.studies.certificates."""

from __future__ import annotations

import pytest

from analysis.studies.certificates import certificate_rows
from proofs.lyapunov.ring import Gains


@pytest.mark.slow
@pytest.mark.parametrize("version", [1, 3])
def test_certificates_are_checked_and_close_to_the_exact_rate(version: int) -> None:
    out = certificate_rows(version, [3, 6, 50], Gains(K_phi=1.0, K_Omega=0.25), full_max_n=6)
    rows = out["rows"]
    assert [(r["method"], r["n"]) for r in rows] == [
        ("full", 3), ("full", 6), ("reduced", 3), ("reduced", 6), ("reduced", 50),
        ("all-n", 3), ("all-n", 6), ("all-n", 50)]
    assert out["family_seconds"] > 0
    for r in rows:
        assert r["checked"], r
        assert r["alpha"] <= r["exact"] * (1 + 1e-9)
        lo = 0.99 if r["method"] != "all-n" else 0.5
        assert r["ratio"] >= lo, r
    with pytest.raises(ValueError, match="method"):
        certificate_rows(1, [3], Gains(), methods=["guess"])
