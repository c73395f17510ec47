"""Slips in the derivation modules that only tests used to catch now change the verdict of
the claim resting on the module: each is planted through the mutate import hook (a fresh
process, as ``encircle mutate`` runs it), and the unmutated claim keeps its verdict."""

from __future__ import annotations

from typing import Any

import pytest

from analysis.commands.verify import SIM_CLAIMS
from analysis.mutate.mapping import ROOT, numba_sensitive
from analysis.mutate.operators import find_site
from analysis.mutate.runner import run_mutant
from proofs.registry import _run_check, all_claims

BY_ID = {c.id: c for c in all_claims(SIM_CLAIMS)}

#: (claim, file, operator, original, replacement, text on the line, nth on it, verdict)
SLIPS = {
    "printed gamma' with + omega": (
        "kinematics-polar", "proofs/kinematics.py", "sign", "sp.sin(gamma) / rho - omega",
        "sp.sin(gamma) / rho + omega", '"gamma_dot": sp.sin(gamma) / rho - omega', None,
        "refuted"),
    "flat map's heading check with r0 phi' / cos": (
        "flatness", "proofs/kinematics.py", "arithmetic", "r0 * p1 * sp.cos(p0)",
        "r0 * p1 / sp.cos(p0)", "vy = r1 * sp.sin(p0) + r0 * p1 * sp.cos(p0)", None,
        "conditional"),
    "closed form of C - I with cos + 1": (
        "circulant-spectra", "proofs/circulant.py", "sign", "sp.cos(2 * sp.pi * m / n) - 1",
        "sp.cos(2 * sp.pi * m / n) + 1", "return sp.cos(2 * sp.pi * m / n) - 1", None,
        "proved"),
    "free-variable phases from 1": (
        "order-v2", "proofs/ordering.py", "constant", "0.0", "1.0",
        "return np.concatenate([[0.0], np.cumsum(d[:-1])])", None, "conditional"),
    "python-control's Euler model with D = 1": (
        "lyapunov-control-crosscheck", "proofs/lyapunov/pyctrl.py", "constant", "0", "1",
        "sys = control.ss(A, np.eye(A.shape[0]), np.eye(A.shape[0]), 0)", 2, "confirmed"),
    "block normalisation's 2 q as q": (
        "lyapunov-v3", "proofs/lyapunov/sdp.py", "constant", "2", "1",
        "cons = [cp.SOC(p + r - 2, cp.vstack([p - r, 2 * q]), axis=0),", 1, "confirmed"),
    "block normalisation's P >= I as P >= I/2": (
        "lyapunov-v3", "proofs/lyapunov/sdp.py", "constant", "2", "1",
        "cons = [cp.SOC(p + r - 2, cp.vstack([p - r, 2 * q]), axis=0),", 0, "confirmed"),
}

#: the same kind of slip in claims whose unmutated check takes a long simulation: their
#: unmutated verdicts are pinned where those runs are (test_claims_closed_loop.py,
#: test_claims_verdicts.py), and the planted ones stop before any simulation
HEAVY_SLIPS = {
    "free-variable phases from 1 (Version 3)": (
        "order-v3", "proofs/ordering.py", "constant", "0.0", "1.0",
        "return np.concatenate([[0.0], np.cumsum(d[:-1])])", None, "refuted"),
    "exact continuous condition with alpha P (p22)": (
        "closed-loop-roa", "proofs/closed_loop.py", "constant", "2", "1",
        "cont = _psd2(", 2, "proved"),
    "exact continuous condition with alpha P (p11)": (
        "closed-loop-roa", "proofs/closed_loop.py", "constant", "2", "1",
        "cont = _psd2(", 0, "proved"),
    "planner gain's tail times (1 - rho)": (
        "closed-loop-iss", "proofs/closed_loop_iss.py", "arithmetic",
        "g * np.sqrt(n) * 2 * rho ** K / (1 - rho)", "g * np.sqrt(n) * 2 * rho ** K * (1 - rho)",
        "tail = g", None, "confirmed"),
}


#: slips in the loop's code: the numpy localizer (in v2-closed-loop's loop since it is
#: held to the compiled bank) and the compiled block's following of a moving target
LOOP_SLIPS = {
    "multi-EKF update skipped on one detection": (
        "v2-closed-loop", "encircle_core/localization/multi_ekf.py", "constant", "0", "1",
        "if len(points) == 0:", 0, "confirmed"),
    "greedy matching reading one row off": (
        "v2-closed-loop", "encircle_core/localization/registration.py", "index",
        "d2[rows, cols]", "d2[rows + 1, cols]", "order = np.argsort(d2[rows, cols]", None,
        "confirmed"),
    "target's y added in the block": (
        "sec6-target-speed", "encircle_core/kernel/period.py", "sign", "pose[c, 1] - ty",
        "pose[c, 1] + ty", "dy = pose[c, 1] - ty", None, "confirmed"),
    "target's y read as its x in the block": (
        "sec6-target-speed", "encircle_core/kernel/period.py", "index", "target[j, 0]",
        "target[j, 1]", "tx, ty = target[j, 0], target[j, 1]", None, "confirmed"),
}


def _planted(cid: str, rel: str, operator: str, original: str, replacement: str,
             line: str, nth: int | None, before: str, seconds: float = 60.0
             ) -> dict[str, Any]:
    """The mutant's record; ``seconds`` stands for the claim's unmutated seconds, which
    sets its timeout (five times that, plus the kernels' recompilation when they must)."""
    site = find_site((ROOT / rel).read_text(), operator, original, replacement, line, nth)
    task = {"file": rel, "site": site.as_dict(), "claims": [cid], "tests": [],
            "numba": numba_sensitive(rel), "test_timeout": 60.0,
            "baseline": {cid: {"verdict": before, "seconds": seconds}}}
    return run_mutant(task)


@pytest.mark.parametrize("slip", sorted(SLIPS))
def test_the_claim_on_the_module_changes_its_verdict_under_the_slip(slip: str) -> None:
    cid, *where, before = SLIPS[slip]
    claim = BY_ID[cid]
    assert _run_check(claim, claim.asserted)["verdict"] == before
    rec = _planted(cid, *where, before)
    assert rec["killed_by_claims"] == [cid], rec.get("claims_note")
    assert not rec["claim_outcomes"][cid].endswith(f"-> {before}")


@pytest.mark.slow
@pytest.mark.parametrize("slip", sorted(HEAVY_SLIPS))
def test_the_claim_on_the_module_changes_its_verdict_before_simulating(slip: str) -> None:
    cid, *where, before = HEAVY_SLIPS[slip]
    rec = _planted(cid, *where, before)
    assert rec["killed_by_claims"] == [cid], rec.get("claims_note")
    assert not rec["claim_outcomes"][cid].endswith(f"-> {before}")


@pytest.mark.slow
@pytest.mark.parametrize("slip", sorted(LOOP_SLIPS))
def test_the_loop_claim_changes_its_verdict_under_the_slip(slip: str) -> None:
    cid, *where, before = LOOP_SLIPS[slip]
    rec = _planted(cid, *where, before, seconds=300.0)  # a timeout is no verdict
    assert rec["killed_by_claims"] == [cid], rec.get("claims_note")
    assert not rec["claim_outcomes"][cid].endswith(f"-> {before}")


def test_the_numpy_localizer_follows_the_compiled_bank_to_round_off() -> None:
    from analysis.claims_versions import LOCALIZER_TOLERANCE, localizer_agreement

    agreement = localizer_agreement(2)
    assert agreement["ok"] and not agreement["unequal"]
    assert agreement["max_abs_difference"] <= LOCALIZER_TOLERANCE

