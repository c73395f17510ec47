"""Which claims and which tests a module's mutants must face: computed, never a hand list.

Both maps are static import closures (every ``import`` anywhere in a file, a package's
lazy export table and dotted module names held as strings included):

* module -> claims: a claim faces a module's mutants when the module is in the closure
  of the module that defines its check (claims of one module share the map). numba code
  inlines across the kernel's files, so a claim reaching any module of
  ``encircle_core/kernel`` faces the mutants of all of them. (A per-claim call trace was
  tried first: under it the claims took several times their untraced CPU, minutes in
  all, for a map that differs only inside claim modules.)
* module -> tests: a test file faces a module's mutants when the module is in its
  closure; those importing it directly come first.
"""

from __future__ import annotations

import ast
import fnmatch
import re
from collections.abc import Iterable
from functools import cache, lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: the modules the claims rest on (docs/architecture.md, "Mutation testing of the code")
TARGETS = ("encircle_core/control/*.py", "encircle_core/kernel/control.py",
           "encircle_core/kernel/period.py",
           "encircle_core/kernel/ring.py", "encircle_core/sensing/laser.py",
           "encircle_core/localization/multi_ekf.py",
           "encircle_core/localization/registration.py", "proofs/kinematics.py",
           "proofs/dfl.py", "proofs/ordering.py", "proofs/circulant.py",
           "proofs/closed_loop.py", "proofs/closed_loop_iss.py", "proofs/lyapunov/*.py")
KERNEL = "encircle_core/kernel/"
_CACHED_JIT = re.compile(r"@(?:numba\.)?n?jit\([^)]*cache=True")


def target_files(root: Path = ROOT) -> list[str]:
    """The target files (relative paths), package ``__init__`` files excluded."""
    out = set()
    for pattern in TARGETS:
        for path in root.glob(pattern):
            if path.name != "__init__.py":
                out.add(path.relative_to(root).as_posix())
    return sorted(out)


def module_name(rel: str) -> str:
    """``encircle_core/control/dfl.py`` -> ``encircle_core.control.dfl``."""
    parts = rel[:-3].split("/")
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


@lru_cache(maxsize=1)
def _module_files(root: Path = ROOT) -> dict[str, str]:
    out = {}
    for pkg in ("encircle_core", "proofs", "analysis"):
        for path in (root / pkg).rglob("*.py"):
            rel = path.relative_to(root).as_posix()
            out[module_name(rel)] = rel
    return out


@cache
def _imports_of(rel: str, root: Path = ROOT) -> frozenset[str]:
    """Repository modules that ``rel`` imports (statically, or names as a string)."""
    files = _module_files(root)
    tree = ast.parse((root / rel).read_text())
    here = module_name(rel).split(".")
    is_pkg = rel.endswith("__init__.py")
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here if is_pkg else here[:-1]
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            names.add(mod)
            names.update(f"{mod}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                node.value in files:
            names.add(node.value)
    out = set()
    for name in names:
        parts = name.split(".")
        for k in range(1, len(parts) + 1):  # importing a.b.c runs a, a.b and a.b.c
            prefix = ".".join(parts[:k])
            if prefix in files:
                out.add(files[prefix])
    return frozenset(out)


@cache
def import_closure(rel: str, root: Path = ROOT) -> frozenset[str]:
    """``rel`` and every repository file reachable through its imports."""
    seen: set[str] = set()
    todo = [rel]
    while todo:
        cur = todo.pop()
        if cur in seen:
            continue
        seen.add(cur)
        todo.extend(_imports_of(cur, root) - seen)
    return frozenset(seen)


@cache
def _reexports(package_rel: str, root: Path = ROOT) -> dict[str, str]:
    """``{name: defining file}`` of a package's ``__init__``: the names it imports from a
    repository module and those of its lazy export table (a dict of name -> module)."""
    files = _module_files(root)
    here = module_name(package_rel).split(".")
    out: dict[str, str] = {}
    for node in ast.walk(ast.parse((root / package_rel).read_text())):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:  # relative to the package itself
                base = here[: len(here) - (node.level - 1)]
                mod = ".".join([*base, node.module] if node.module else base)
            for alias in node.names:
                if mod in files:
                    out[alias.asname or alias.name] = files[mod]
        elif isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values, strict=True):
                if isinstance(key, ast.Constant) and isinstance(value, ast.Constant) and \
                        isinstance(key.value, str) and value.value in files:
                    out[key.value] = files[value.value]
    return out


@cache
def direct_imports(rel: str, root: Path = ROOT) -> frozenset[str]:
    """The repository files ``rel`` imports, with the defining file of each name it takes
    from a package (``from encircle_core.localization import MultiEKF`` reaches
    ``multi_ekf.py`` as directly as importing it by its path); a test importing one kernel
    module reaches all of them (numba inlines across the kernel's files)."""
    files = _module_files(root)
    out = set(_imports_of(rel, root))
    for node in ast.walk(ast.parse((root / rel).read_text())):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module in files \
                and files[node.module].endswith("__init__.py"):
            provided = _reexports(files[node.module], root)
            out.update(provided[a.name] for a in node.names if a.name in provided)
    if any(f.startswith(KERNEL) for f in out):
        out.update(f for f in files.values() if f.startswith(KERNEL))
    return frozenset(out)


def tests_for(target: str, root: Path = ROOT, direct_only: bool = False) -> list[str]:
    """Test files whose import closure holds ``target``; those importing it directly
    (:func:`direct_imports`) first (they are the likeliest to fail fast), each group by
    name; with ``direct_only`` (quick mode) only those."""
    direct, indirect = [], []
    for path in sorted((root / "tests").glob("test_*.py")):
        rel = path.relative_to(root).as_posix()
        if target in direct_imports(rel, root):
            direct.append(rel)
        elif not direct_only and target in import_closure(rel, root):
            indirect.append(rel)
    return direct + indirect


def claim_files(claims: Iterable[object], root: Path = ROOT) -> dict[str, list[str]]:
    """``{claim id: the files its check can reach}``: the import closure of the module
    that defines the check."""
    files = _module_files(root)
    return {c.id: sorted(import_closure(files[c.check.__module__], root)) for c in claims}


def claims_for(target: str, files_by_claim: dict[str, Iterable[str]]) -> list[str]:
    """Claims that can reach ``target`` (any kernel module: all of them)."""
    out = []
    for cid, files in files_by_claim.items():
        files = set(files)
        if target in files or (target.startswith(KERNEL) and
                               any(f.startswith(KERNEL) for f in files)):
            out.append(cid)
    return out


def numba_sensitive(target: str, root: Path = ROOT) -> bool:
    """Whether ``target`` defines numba functions compiled into the on-disk cache.

    numba freezes the globals of a compiled function's own module and keys its cache on
    that file alone, so a cached kernel would hide a mutant of its module (and of any
    kernel module it inlines); such mutants run with a fresh, empty numba cache, which
    also keeps their compilations out of the shared one. Other modules only hand values
    to the kernels at run time and need none.
    """
    return bool(_CACHED_JIT.search((root / target).read_text()))


@cache
def _module_imports(rel: str, root: Path = ROOT) -> frozenset[str]:
    """The repository files ``rel`` takes names from: the modules it imports (not the
    packages around them, whose ``__init__`` puts nothing into ``rel``'s globals) and the
    defining file of each name it takes from a package."""
    files = _module_files(root)
    out: set[str] = set()
    for node in ast.walk(ast.parse((root / rel).read_text())):
        if isinstance(node, ast.Import):
            out.update(files[a.name] for a in node.names if a.name in files)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module in files:
            source = files[node.module]
            if not source.endswith("__init__.py"):
                out.add(source)
                continue
            provided = _reexports(source, root)
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                if sub in files:
                    out.add(files[sub])
                elif a.name in provided:
                    out.add(provided[a.name])
    out.discard(rel)
    return frozenset(out)


def numba_reusable(target: str, root: Path = ROOT) -> list[str]:
    """The files whose cached kernels a mutant of ``target`` may load from the shared
    numba cache: every file with cached kernels that cannot hold ``target``'s code, i.e.
    from which ``target`` is not reachable through the names each file takes from the
    modules it imports (a kernel calls only the compiled functions in its globals, and
    numba compiles a callee into its caller's cached object). :func:`numba_sensitive`
    says why the others recompile."""
    files = _module_files(root).values()
    cached = sorted(f for f in files if numba_sensitive(f, root))
    out = []
    for rel in cached:
        seen, todo = set(), [rel]
        while todo:
            cur = todo.pop()
            if cur not in seen:
                seen.add(cur)
                todo.extend(_module_imports(cur, root) - seen)
        if target not in seen:
            out.append(rel)
    return out


def matches(rel: str, patterns: Iterable[str]) -> bool:
    """Whether ``rel`` matches one of the glob ``patterns``."""
    return any(fnmatch.fnmatch(rel, p) for p in patterns)
