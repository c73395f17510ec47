"""A proved claim's check may not enumerate team sizes (proofs/enumeration.py): the audit
sees a planted enumerating check under every size name, lowers its "proved", and finds no
concrete n in any registered proved claim (caches cleared before each, so a helper cached
by an earlier claim is recomputed and seen)."""

from __future__ import annotations

import os

import pytest
import sympy as sp

from proofs.enumeration import SIZE_NAMES, clear_caches, concrete_team_sizes
from proofs.registry import Claim, Result, all_claims, mutant, run_claim

HERE = os.path.dirname(os.path.abspath(__file__))


def _sample_for(name: str):
    """A check that computes its statement at n = 3..6, the team size bound to ``name``
    (compiled with this file's name, so the audit's folder filter sees it)."""
    src = (f"def inner({name}):\n    return {name} * {name}\n\n"
           f"def check(a):\n    total = 0\n    for {name} in range(3, 7):\n"
           f"        total += inner({name})\n"
           f"    return Result('proved' if a['ok'] else 'open', ('planted',), "
           f"{{'total': total}})\n")
    space = {"Result": Result}
    exec(compile(src, __file__, "exec"), space)
    return space["check"]


@pytest.mark.parametrize("name", SIZE_NAMES)
def test_audit_sees_concrete_sizes_under_each_name(name):
    check = _sample_for(name)
    _, sizes = concrete_team_sizes(check, {"ok": True}, roots=(HERE,))
    assert any(v == [3, 4, 5, 6] for v in sizes.values()), sizes


def test_audit_ignores_symbolic_n():
    def check(a):
        n = sp.Symbol("n", positive=True, integer=True)
        k = sp.Symbol("k")
        return Result("proved", ("sympy",), {"sum": str(sp.summation(k, (k, 1, n)))})

    _, sizes = concrete_team_sizes(check, {}, roots=(HERE,))
    assert sizes == {}


def test_sympy_integer_size_is_seen():
    def check(a):
        n = sp.Symbol("n").subs(sp.Symbol("n"), 5)
        return Result("proved", ("sympy",), {"n": int(n)})

    _, sizes = concrete_team_sizes(check, {}, roots=(HERE,))
    assert list(sizes.values()) == [[5]]


def test_run_claim_lowers_proved_that_enumerates(monkeypatch):
    import proofs.enumeration as en

    monkeypatch.setattr(en, "_ROOT", HERE + os.sep)
    claim = Claim("planted-enumeration", "test", "a proof by samples", _sample_for("n"),
                  {"ok": True}, (mutant("not ok", ok=False),),
                  {"n": "all n >= 3", "gains": "none"})
    rec = run_claim(claim)
    assert rec["verdict"] == "confirmed" and rec["unaudited_verdict"] == "proved"
    assert any(v == [3, 4, 5, 6] for v in rec["enumerated_n"].values())


@pytest.mark.slow
def test_no_proved_claim_enumerates_n():
    proved = []
    for c in all_claims():
        if not c.scope["n"].startswith("all n"):  # cannot be proved (test_claims_mutation)
            continue
        clear_caches()
        res, sizes = concrete_team_sizes(c.check, c.asserted)
        if res.verdict == "proved":
            proved.append(c.id)
            assert sizes == {}, (c.id, sizes)
    assert len(proved) >= 10, proved


@pytest.mark.parametrize("verdict", ["proved", "confirmed"])
def test_only_a_proved_verdict_is_rerun_under_the_audit(verdict):
    """Tracing slows a check 2-4x and can lower only "proved": a proved check runs a second
    time, traced, and that run's record stands; any other verdict runs once, untraced."""
    import sys

    traced = []

    def check(a):
        traced.append(sys.gettrace() is not None)
        return Result(a["v"], ("planted",), {"run": len(traced)})

    claim = Claim("planted-audit", "test", "a statement", check, {"v": verdict},
                  (mutant("open", v="open"),), {"n": "all n >= 1", "gains": "none"})
    rec = run_claim(claim)
    assert rec["verdict"] == verdict
    if verdict == "proved":
        assert traced == [False, True] and rec["audited"] and rec["evidence"]["run"] == 2
    else:
        assert traced == [False] and "audited" not in rec


EVASIONS = {
    "loop variable k": "total = 0\n    for k in range(3, 7):\n        total += k * k\n",
    "loop variable s": "total = 0\n    for s in range(3, 7):\n        total += s * s\n",
    "float team size": "n = 5.0\n    total = n * n\n",
    "0-d numpy team size": "n = np.array(6)\n    total = int(n) ** 2\n",
    "inline 5 x 5 matrix": "M = np.eye(5) - 0.5 * (np.roll(np.eye(5), 1, 0) + "
                           "np.roll(np.eye(5), -1, 0))\n    total = float(np.trace(M))\n",
    "inline sympy matrix": "M = sp.Matrix(5, 5, lambda i, j: (i - j) % 5)\n"
                           "    total = int(M.trace())\n",
    "gains sampled over {0.1, 1, 10}": "total = 0.0\n    for K_phi in (0.1, 1.0, 10.0):\n"
                                       "        total += 1 - K_phi\n",
}


def _evading(body: str):
    """A proved check whose statement is computed by ``body`` (compiled with this file's
    name, so the audit's folder filter sees it)."""
    src = (f"def check(a):\n    {body}"
           f"    return Result('proved', ('planted',), {{'total': float(total)}})\n")
    space = {"Result": Result, "np": __import__("numpy"), "sp": sp}
    exec(compile(src, __file__, "exec"), space)
    return space["check"]


@pytest.mark.parametrize("evasion", sorted(EVASIONS))
def test_audit_lowers_a_proof_by_samples_however_it_is_written(evasion, monkeypatch):
    import proofs.enumeration as en

    monkeypatch.setattr(en, "_ROOT", HERE + os.sep)
    claim = Claim("planted-evasion", "test", "a proof by samples", _evading(EVASIONS[evasion]),
                  {"ok": True}, (mutant("not ok", ok=False),),
                  {"n": "all n >= 3", "gains": "all K_phi > 0"})
    rec = run_claim(claim)
    assert rec["verdict"] == "confirmed" and rec["unaudited_verdict"] == "proved", evasion
    assert rec["enumerated_n"], evasion


def test_audit_sees_a_team_size_held_inside_encircle_core():
    """The check's own frame is outside every watched folder; the size shows in the
    runtime's ring code it calls into."""
    import numpy as np

    from encircle_core.control.ordering import ring_neighbours

    space = {"Result": Result, "np": np, "ring": ring_neighbours}
    exec(compile("def check(a):\n    nb = ring(np.linspace(0.0, 6.0, 5))\n"
                 "    return Result('proved', ('planted',), {'succ': nb.succ.tolist()})\n",
                 "<planted outside the packages>", "exec"), space)
    claim = Claim("planted-runtime", "test", "a proof by samples", space["check"], {"ok": 1},
                  (mutant("not ok", ok=0),), {"n": "all n >= 3", "gains": "none"})
    rec = run_claim(claim)
    assert rec["verdict"] == "confirmed"
    assert any(k.startswith("ordering.py:") for k in rec["enumerated_n"]), rec["enumerated_n"]
