"""Which optional extra of the ``encircle`` distribution a command needs, and whether it is
installed (docs/architecture.md, "Release and documentation site").

``pip install encircle`` brings the runtime only; a command that needs more fails at once
with one line naming the extra (:class:`MissingExtraError`, exit status 2) instead of a
traceback half-way through. The extras' contents have one source, pyproject.toml: read
from the file itself in a source checkout (an editable install's metadata may predate it),
else from the installed distribution's metadata.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import tomllib
from functools import cache
from pathlib import Path

from encircle_core.errors import ConfigError

__all__ = ["COMMAND_EXTRAS", "MissingExtraError", "extra_for_module", "extra_requirements",
           "missing_extras", "needed_extras", "require_extras"]

DISTRIBUTION = "encircle"
#: The extras each command needs whatever its options (see :func:`needed_extras`).
COMMAND_EXTRAS: dict[str, tuple[str, ...]] = {
    "plot": ("plot",),
    "campaign": ("plot",),
    "verify": ("verify",),
    "certify": ("verify",),
    "bench": ("verify",),
    "design": ("design",),
    "report": ("notebooks",),
    "export": ("ros",),
    "localize": ("ros",),
    "mutate": ("verify", "test"),  # it runs the tests, the full run under coverage.py
    "sil": ("sil",),
}
_NAME = re.compile(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?")
_EXTRA_MARKER = re.compile(r"""extra\s*==\s*['"]([^'"]+)['"]""")


class MissingExtraError(ConfigError):
    """A command needs an extra that is not installed; the message is the whole line."""


def _normalize(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


@cache
def _declared() -> dict[str, tuple[str, ...]]:
    """Extra -> its requirement strings, as pyproject.toml or the metadata declare them."""
    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    if pyproject.is_file():
        project = tomllib.loads(pyproject.read_text(encoding="utf-8")).get("project", {})
        if project.get("name") == DISTRIBUTION:
            return {k: tuple(v) for k, v in project.get("optional-dependencies", {}).items()}
    from importlib import metadata  # only here and below: it is slow to import

    try:
        requires = metadata.requires(DISTRIBUTION) or []
    except metadata.PackageNotFoundError:
        return {}
    out: dict[str, list[str]] = {}
    for req in requires:
        requirement, _, marker = req.partition(";")
        if found := _EXTRA_MARKER.search(marker):
            out.setdefault(found.group(1), []).append(requirement)
    return {k: tuple(v) for k, v in out.items()}


def extra_requirements(extra: str) -> list[str]:
    """The distributions ``extra`` brings (normalized names), its own ``encircle[...]``
    references expanded; an extra not declared brings nothing."""
    seen: set[str] = set()
    out: list[str] = []

    def walk(name: str) -> None:
        if name in seen:
            return
        seen.add(name)
        for req in _declared().get(name, ()):
            match = _NAME.match(req)
            if match is None:
                continue
            dist = _normalize(match.group(1))
            if dist == DISTRIBUTION:
                for inner in (match.group(2) or "").split(","):
                    if inner.strip():
                        walk(inner.strip())
            elif dist not in out:
                out.append(dist)

    walk(extra)
    return out


@cache
def _import_names() -> dict[str, list[str]]:
    """Normalized distribution name -> its top-level import names (installed ones)."""
    from importlib import metadata

    out: dict[str, list[str]] = {}
    for module, dists in metadata.packages_distributions().items():
        for dist in dists:
            out.setdefault(_normalize(dist), []).append(module)
    return out


def _importable(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # refused by an import hook, or a broken entry
        return False


def _installed(dist: str) -> bool:
    """Whether ``dist`` can be imported: its own name first (cheap), else every top-level
    name the distribution installs (PyYAML is ``yaml``)."""
    if _importable(dist.replace("-", "_")):
        return True
    names = _import_names().get(dist)
    return bool(names) and all(_importable(name) for name in names)


def missing_extras(extras: tuple[str, ...] | list[str]) -> list[str]:
    """The extras among ``extras`` of which some distribution cannot be imported."""
    return [e for e in extras if not all(_installed(d) for d in extra_requirements(e))]


def needed_extras(command: str, args: argparse.Namespace) -> list[str]:
    """The extras ``command`` needs with these options: :data:`COMMAND_EXTRAS`, plus
    ``plot`` for ``--plot`` and ``dask`` for ``--executor dask`` or ``--full``."""
    extras = list(COMMAND_EXTRAS.get(command, ()))
    if getattr(args, "plot", False) is True:
        extras.append("plot")
    if getattr(args, "executor", None) == "dask" or getattr(args, "full", False) is True:
        extras.append("dask")
    return list(dict.fromkeys(extras))


def _message(command: str, extras: list[str]) -> str:
    names = " and ".join(f"'{e}'" for e in extras)
    return (f"encircle {command} needs the {names} extra{'s' if len(extras) > 1 else ''}: "
            f"pip install \"{DISTRIBUTION}[{','.join(extras)}]\"")


def require_extras(command: str, args: argparse.Namespace) -> None:
    """Raise :class:`MissingExtraError` naming every extra ``command`` needs and lacks."""
    if missing := missing_extras(needed_extras(command, args)):
        raise MissingExtraError(_message(command, missing))


def extra_for_module(command: str, module: str) -> MissingExtraError | None:
    """The error for a command that failed importing ``module``, when an extra (the first
    declaring its distribution directly) brings it; ``None`` for any other module."""
    from importlib import metadata

    top = module.partition(".")[0]
    dists = {_normalize(d) for d in metadata.packages_distributions().get(top, [top])}
    for extra, reqs in _declared().items():
        direct = {_normalize(m.group(1)) for r in reqs if (m := _NAME.match(r))}
        if dists & direct:
            return MissingExtraError(_message(command, [extra]))
    return None
