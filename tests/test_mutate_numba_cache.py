"""A kernel mutant recompiles only the kernels that can hold its code: the others come
from the shared numba cache (:func:`analysis.mutate.mapping.numba_reusable`, copied by
:func:`analysis.mutate.runner.seed_numba_cache`)."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path
from types import CodeType

import pytest
from numba.core.registry import CPUDispatcher

from analysis.mutate import mapping
from analysis.mutate.runner import ROOT, seed_numba_cache

KERNEL_TARGETS = [t for t in mapping.target_files() if mapping.numba_sensitive(t)]


def _names(code: CodeType) -> set[str]:
    out = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, CodeType):
            out |= _names(const)
    return out


def compiled_reach(module: str) -> set[str]:
    """The files of every compiled function that the compiled functions of ``module``
    call, directly or through others (read off the live dispatchers' globals)."""
    todo = [d for d in vars(importlib.import_module(module)).values()
            if isinstance(d, CPUDispatcher) and d.__module__ == module]
    seen: set[int] = set()
    files: set[str] = set()
    while todo:
        d = todo.pop()
        if id(d) in seen:
            continue
        seen.add(id(d))
        files.add(Path(d.py_func.__code__.co_filename).resolve().relative_to(ROOT).as_posix())
        for name in _names(d.py_func.__code__):
            callee = d.py_func.__globals__.get(name)
            if isinstance(callee, CPUDispatcher):
                todo.append(callee)
    return files


@pytest.mark.parametrize("target", KERNEL_TARGETS)
def test_no_reused_kernel_calls_a_compiled_function_of_the_target(target: str) -> None:
    reusable = mapping.numba_reusable(target)
    cached = [f for f in mapping._module_files().values() if mapping.numba_sensitive(f)]
    assert target not in reusable
    for rel in reusable:
        assert target not in compiled_reach(mapping.module_name(rel)), rel
    # the walk sees a call where there is one: the kernels left out do reach the target
    for rel in set(cached) - set(reusable) - {target}:
        reach = compiled_reach(mapping.module_name(rel))
        if len(reach) > 1:
            assert target in reach, rel


_COUNT = """
import json, sys
from numba.core.registry import CPUDispatcher
from encircle_core.sim.warmup import warm_up
warm_up()
per = {}
for name, mod in list(sys.modules.items()):
    if name.startswith("encircle_core."):
        for obj in vars(mod).values():
            if isinstance(obj, CPUDispatcher) and obj.__module__ == name:
                counts = per.setdefault(name, [0, 0])
                counts[0] += sum(obj.stats.cache_hits.values())
                counts[1] += sum(obj.stats.cache_misses.values())
print(json.dumps(per))
"""


@pytest.mark.slow
def test_a_seeded_cache_loads_the_kernels_out_of_reach_and_compiles_the_rest(
        tmp_path: Path) -> None:
    target = "encircle_core/kernel/period.py"
    reusable = mapping.numba_reusable(target)
    assert seed_numba_cache(tmp_path, reusable) > 0
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path),
           "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, "-c", _COUNT], env=env, capture_output=True,
                         text=True, check=True, timeout=900).stdout
    per = json.loads(out.strip().splitlines()[-1])
    reused = {mapping.module_name(rel) for rel in reusable}
    for module, (hits, misses) in per.items():
        if module in reused:
            assert misses == 0 and hits > 0, (module, hits, misses)
        elif hits or misses:
            assert module == mapping.module_name(target) and misses > 0, (module, per)
    assert per[mapping.module_name(target)][1] > 0
