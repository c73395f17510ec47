"""Which tests execute each line of the target modules: the full run's test selection.

A mutant that no claim kills faces tests. By the import map alone, a mutant of
``encircle_core`` faces nearly every test file (the package's ``__init__`` files import
most of it), so one survivor cost the whole fast lane. coverage.py records, per line of
the targets, the tests that executed it (their setup, call and teardown, fixtures
included: :mod:`analysis.mutate.coverage_plugin`), in one run of the fast lane on the
unmutated code; a mutant then faces the tests that ran its line. A line no test ran in
the test process (a compiled kernel's body, code run only in a child process, a line run
at import) has no entry, and its mutant faces the import map's test files as before: the
selection narrows only where coverage saw the line run.
The map is computed once per code version and kept beside the baseline.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from analysis.mutate import mapping

ROOT = mapping.ROOT
#: how the tests are attributed (part of the cached map's key and of a run's identity)
ATTRIBUTION = "node id over setup, call and teardown"


def test_id(context: str, root: Path = ROOT) -> str | None:
    """The pytest node id a context names (:mod:`analysis.mutate.coverage_plugin` labels
    each test's phases with it), or None for the empty context (code run outside a test:
    collection, imports) and for anything but a test file here."""
    path = context.split("::", 1)[0]
    if "::" not in context or not path.startswith("tests/") or not (root / path).is_file():
        return None
    return context


def collect(targets: Sequence[str], test_files: Sequence[str], timeout: float = 7200.0
            ) -> dict[str, dict[int, list[str]]]:
    """Run the fast lane of ``test_files`` once under coverage.py, each test's phases
    under its node id (:mod:`analysis.mutate.coverage_plugin`), measuring ``targets``;
    returns ``{target: {line: [test ids]}}``."""
    import coverage

    with tempfile.TemporaryDirectory(prefix="encircle-coverage-") as tmp:
        rc = Path(tmp) / "coveragerc"
        data = Path(tmp) / "coverage.data"
        rc.write_text("[run]\ninclude =\n"
                      + "".join(f"    {ROOT / t}\n" for t in targets))
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        subprocess.run([sys.executable, "-m", "coverage", "run", f"--rcfile={rc}",
                        f"--data-file={data}", "-m", "pytest", "-q", "-p", "no:cacheprovider",
                        "-p", "analysis.mutate.coverage_plugin", "-m", "not slow",
                        "--no-header", *test_files], cwd=ROOT, env=env,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=timeout,
                       check=False)
        if not data.is_file():
            raise RuntimeError("the coverage run of the tests wrote no data")
        db = coverage.CoverageData(basename=str(data))
        db.read()
        out: dict[str, dict[int, list[str]]] = {}
        for measured in db.measured_files():
            rel = Path(measured).resolve().relative_to(ROOT).as_posix()
            lines = {}
            for line, contexts in db.contexts_by_lineno(measured).items():
                ids = sorted({i for c in contexts if (i := test_id(c)) is not None})
                if ids:
                    lines[int(line)] = ids
            out[rel] = lines
    return out


def line_map(targets: Sequence[str], code_key: str, root: Path | None = None
             ) -> dict[str, dict[int, list[str]]]:
    """:func:`collect` over the targets and every test file their import map reaches,
    cached under the record cache's folder for this code."""
    from encircle_core.io import write_json_atomic
    from proofs.record_cache import default_root

    tests = sorted({t for target in targets for t in mapping.tests_for(target)})
    key = hashlib.sha256("\0".join([code_key, ATTRIBUTION, *targets]).encode()).hexdigest()
    path = (root or default_root()) / "mutate" / f"coverage-{key[:20]}.json"
    if path.is_file():
        raw: dict[str, Any] = json.loads(path.read_text())
    else:
        found = collect(targets, tests)
        raw = {rel: {str(k): v for k, v in lines.items()} for rel, lines in found.items()}
        write_json_atomic(path, raw)
    return {rel: {int(k): v for k, v in lines.items()} for rel, lines in raw.items()}
