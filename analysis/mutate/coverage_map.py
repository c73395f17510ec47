"""Which tests execute each line of the target modules: the full run's test selection.

A mutant that no claim kills faces tests. By the import map alone, a mutant of
``encircle_core`` faces nearly every test file (the package's ``__init__`` files import
most of it), so one survivor cost the whole fast lane. coverage.py records, per line of
the targets, the test functions that executed it (``dynamic_context = test_function``),
in one run of the fast lane on the unmutated code; a mutant then faces the tests that ran
its line. A line no test ran in the test process (a compiled kernel's body, code run only
in a child process, a line run at import) has no entry, and its mutant faces the import
map's test files as before: the selection narrows only where coverage saw the line run.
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


def test_id(context: str, root: Path = ROOT) -> str | None:
    """``test_kernel.test_x`` (coverage's test-function context: the test module as
    pytest imports it, then the function) -> the pytest id ``tests/test_kernel.py::test_x``
    (``::Class::method`` for a method); None for the empty context (code run outside a
    test: collection, imports) and for a module that is not a test file here."""
    parts = context.split(".")
    if len(parts) < 2 or not (root / "tests" / f"{parts[0]}.py").is_file():
        return None
    return f"tests/{parts[0]}.py::" + "::".join(parts[1:])


def collect(targets: Sequence[str], test_files: Sequence[str], timeout: float = 7200.0
            ) -> dict[str, dict[int, list[str]]]:
    """Run the fast lane of ``test_files`` once under coverage.py with test-function
    contexts, measuring ``targets``; returns ``{target: {line: [test ids]}}``."""
    import coverage

    with tempfile.TemporaryDirectory(prefix="encircle-coverage-") as tmp:
        rc = Path(tmp) / "coveragerc"
        data = Path(tmp) / "coverage.data"
        rc.write_text("[run]\ndynamic_context = test_function\ninclude =\n"
                      + "".join(f"    {ROOT / t}\n" for t in targets))
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        subprocess.run([sys.executable, "-m", "coverage", "run", f"--rcfile={rc}",
                        f"--data-file={data}", "-m", "pytest", "-q", "-p", "no:cacheprovider",
                        "-m", "not slow", "--no-header", *test_files], cwd=ROOT, env=env,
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
    key = hashlib.sha256((code_key + "\0" + " ".join(targets)).encode()).hexdigest()
    path = (root or default_root()) / "mutate" / f"coverage-{key[:20]}.json"
    if path.is_file():
        raw: dict[str, Any] = json.loads(path.read_text())
    else:
        found = collect(targets, tests)
        raw = {rel: {str(k): v for k, v in lines.items()} for rel, lines in found.items()}
        write_json_atomic(path, raw)
    return {rel: {int(k): v for k, v in lines.items()} for rel, lines in raw.items()}
