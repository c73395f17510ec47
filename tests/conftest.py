"""Shared fixtures, and the Hypothesis profiles.

Profiles: ``ci`` (derandomized, no example database, no deadline, the failing example's
blob printed, so that a CI run is the same run every time) and ``dev`` (Hypothesis'
defaults: random examples, the failures remembered in ``.hypothesis/``).
``HYPOTHESIS_PROFILE`` chooses one; without it CI (``CI`` set, as CI sets it) runs ``ci``
and a developer ``dev``.
"""

from __future__ import annotations

import copy
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh seeded generator per test, so tests stay independent."""
    return np.random.default_rng(12345)


@pytest.fixture
def checks_during(monkeypatch: pytest.MonkeyPatch) -> Any:
    """``checks_during(run)``: how many dataclass field checks ``run()`` makes (the
    parameter layer's, :func:`encircle_core.parameters.field_problems_of`)."""
    import encircle_core.parameters as parameters

    calls: list[str] = []
    real = parameters.field_problems_of

    def counting(obj: Any, owner: str, **keywords: Any) -> list[str]:
        calls.append(owner)
        return real(obj, owner, **keywords)

    monkeypatch.setattr(parameters, "field_problems_of", counting)

    def count(run: Any) -> int:
        calls.clear()
        run()
        return len(calls)

    return count


@dataclass
class QuickReport:
    """The quick report built once: its folder, and each notebook as it was executed for
    it (before its widgets were flattened for the HTML page), by file stem."""

    out: Path
    notebooks: dict[str, Any] = field(default_factory=dict)


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory: pytest.TempPathFactory) -> QuickReport:
    """One quick build of the whole report through the command line, for the session.

    The costliest fixture (every claim, paper figure, campaign, notebook and benchmark), so
    built once, at the report's smallest size (``--quick``); it executes every notebook in
    its quick mode, which is what tests/test_notebooks.py checks, so the executed
    notebooks are kept for it rather than executed a second time."""
    from analysis.cli import main
    from analysis.report import notebooks

    report = QuickReport(tmp_path_factory.mktemp("report") / "reports")
    execute, flatten = notebooks.execute, notebooks.flatten_widgets
    running: list[str] = []

    def execute_and_keep(path: Path, quick: bool) -> Any:
        running[:] = [Path(path).stem]
        return execute(path, quick)

    def keep_then_flatten(nb: Any) -> int:
        report.notebooks[running[0]] = copy.deepcopy(nb)
        return flatten(nb)

    with pytest.MonkeyPatch.context() as mp:
        # the notebooks' kernels import this checkout, whatever the installed one is
        mp.setenv("PYTHONPATH", os.pathsep.join(
            [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
        mp.setattr(notebooks, "execute", execute_and_keep)
        mp.setattr(notebooks, "flatten_widgets", keep_then_flatten)
        assert main(["report", "--out", str(report.out), "--quick", "--no-progress"]) == 0
    return report


@pytest.fixture(scope="session")
def claims_with_mutants() -> list[dict[str, Any]]:
    """Every registered claim checked with its mutants, once per session (two workers):
    tests/test_claims_mutation.py reads the mutants of this run, tests/test_claims_verdicts.py
    the verdicts and records, rather than each checking the claims again."""
    from proofs.registry import run_claims

    return run_claims(mutants=True, workers=2)


#: Fixtures that cost several seconds or more each (the quick report minutes; a claim run
#: with its mutants, a gain design, a long laser run seconds to a minute): every test that
#: uses one is slow, wherever it is defined.
SLOW_FIXTURES = frozenset({
    "quick_report",                 # this file: the whole quick report
    "claims_with_mutants",          # this file: every claim with its mutants
    "records",                      # test_lyapunov_claims, test_claims_sim: claim runs
    "record",                       # test_claims_identification: the silent-target claim
    "roa_record", "iss_record",     # test_claims_closed_loop: the closed-loop claims
    "designed",                     # test_design: an IPOPT design and its runs
    "laser_run",                    # test_laser_loop: a laser run
    "lossy",                        # test_radio_laser: a laser run on a lossy radio
    "outputs",                      # test_campaign_dask: a campaign on three executors
    "family_v3",                    # test_lyapunov: the all-n certificate family
    "whole_run",                    # test_mutate_resume: a small mutation run
})


#: Session fixtures built once per process: under pytest-xdist every test that uses one
#: runs on the same worker (``--dist loadgroup``), so each is still built once per run.
SHARED_FIXTURES = ("quick_report", "claims_with_mutants")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark slow every test that uses one of :data:`SLOW_FIXTURES` (``make check`` leaves
    them out; ``make test`` runs them), and group the users of each of
    :data:`SHARED_FIXTURES` on one worker."""
    for item in items:
        names = getattr(item, "fixturenames", ())
        if SLOW_FIXTURES.intersection(names):
            item.add_marker(pytest.mark.slow)
        shared = [name for name in SHARED_FIXTURES if name in names]
        if shared:
            item.add_marker(pytest.mark.xdist_group(shared[0]))
