"""The lines of a scenario's field errors (pydantic's), one per problem.

Paths name robots by id (``robots[id=3].pose``) and other list items by index
(``events[1].time``); an unknown key comes with the nearest known one ("did you mean");
values are shown only when short. :func:`field_problems` also returns the locations the
errors concern, so that the cross-field checks (:mod:`encircle_core.sim.scenario_checks`)
skip what a field error already reports (docs/architecture.md, "Configuration").
"""

from __future__ import annotations

import difflib
import typing
from collections import Counter
from typing import Any

from pydantic import BaseModel, ValidationError, ValidationInfo

__all__ = ["CHECKS_OUTSIDE", "PathNames", "checked_outside", "element_model",
           "field_problems", "short_value"]

Loc = tuple[Any, ...]

#: The validation context under which the models leave their cross-field checks to
#: ``scenario_from_dict``, which runs them on the raw mapping beside the field errors.
CHECKS_OUTSIDE = {"cross_field_checks": "outside"}


def checked_outside(info: ValidationInfo) -> bool:
    """Whether a model's validator should leave its cross-field checks to the scenario's
    pass (the validation runs under :data:`CHECKS_OUTSIDE`)."""
    return bool(info.context) and info.context.get("cross_field_checks") == "outside"


class PathNames:
    """Dotted paths into one scenario mapping: ``robots[id=3]`` for a robot whose id is a
    valid, unique integer (``robots[2]``, its list index, otherwise), ``[k]`` for the other
    list items, parts over 40 characters cut short."""

    def __init__(self, data: Any) -> None:
        self.data = data
        robots = data.get("robots") if isinstance(data, dict) else None
        self.robot_ids: dict[int, int] = {}
        if isinstance(robots, list):
            ids = [_valid_id(r.get("id")) if isinstance(r, dict) else None for r in robots]
            uses = Counter(ids)
            self.robot_ids = {k: rid for k, rid in enumerate(ids)
                              if rid is not None and uses[rid] == 1}

    def robot(self, k: int) -> str:
        """``robots[id=N]`` for the robot at list index ``k`` (``robots[k]`` without a
        valid unique id)."""
        rid = self.robot_ids.get(k)
        return f"robots[{k}]" if rid is None else f"robots[id={rid}]"

    def dotted(self, loc: Loc) -> str:
        """``loc`` (pydantic's location: keys and list indices) as a path."""
        parts = [p for p in loc if p != "[key]"]
        out, node = "", self.data
        for i, part in enumerate(parts):
            if isinstance(node, list) and isinstance(part, int):
                out = self.robot(part) if i == 1 and parts[0] == "robots" else f"{out}[{part}]"
                node = node[part] if 0 <= part < len(node) else None
                continue
            text = str(part)
            text = text if len(text) <= 40 else f"{text[:30]}...({len(text)} characters)"
            out = f"{out}.{text}" if out else text
            node = node.get(part) if isinstance(node, dict) else None
        return out


def _valid_id(value: Any) -> int | None:
    """``value`` when it is a valid robot id (an integer >= 0, not a bool)."""
    if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
        return value
    return None


def field_problems(exc: ValidationError, data: dict[str, Any],
                   root: type[BaseModel]) -> tuple[list[str], set[Loc]]:
    """Every problem of a failed validation of ``data`` against ``root``, one line each, and
    the locations they concern.

    Unknown keys come with the nearest known key ("did you mean ..."), whose missing-key line
    they then replace; missing keys follow, sorted by path. The locations are those of the
    errors and of the keys an unknown key was probably meant to be.
    """
    names = PathNames(data)
    errors = exc.errors(include_url=False)
    missing = {tuple(e["loc"]) for e in errors if e["type"] == "missing"}
    bad: set[Loc] = {tuple(e["loc"]) for e in errors}
    explained: set[Loc] = set()
    lines: list[str] = []
    for err in errors:
        loc = tuple(err["loc"])
        dotted = names.dotted(loc)
        if err["type"] == "extra_forbidden":
            prefix, key = loc[:-1], str(loc[-1])
            absent = [str(m[-1]) for m in missing if m[:-1] == prefix]
            known = absent + sorted(known_keys(root, prefix) - set(absent))
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = ""
            if close:
                hint = f" (did you mean {close[0]}?)"
                explained.add((*prefix, close[0]))
            lines.append(f"unknown key {dotted!r}{hint}")
            continue
        if err["type"] == "missing":
            continue  # after the unknown keys, which may explain them
        msg = err["msg"].removeprefix("Value error, ").removeprefix("Assertion failed, ")
        for line in msg.splitlines():
            if not dotted or line.startswith(dotted) or f"{dotted}." in line:
                lines.append(line)
            elif err["type"] in ("value_error", "assertion_error") or "input" not in err:
                lines.append(f"{dotted}: {line}")
            else:
                lines.append(f"{dotted}: {line} (got {short_value(err['input'])})")
    present = {tuple(e["loc"][:len(m)]) for e in errors for m in missing
               if e["type"] != "missing" and len(e["loc"]) >= len(m)}
    for m in sorted(missing - explained, key=names.dotted):
        near = [str(p[-1]) for p in present if p[:-1] == m[:-1] and p != m]
        close = difflib.get_close_matches(str(m[-1]), near, n=1, cutoff=0.6)
        hint = f" (is {close[0]!r} meant to be {str(m[-1])!r}?)" if close else ""
        lines.append(f"missing key {names.dotted(m)!r}{hint}")
    return lines, bad | explained


def short_value(value: Any) -> str:
    """``repr(value)``, or a description of it when that is longer than 60 characters."""
    text = repr(value)
    if len(text) <= 60:
        return text
    if isinstance(value, list | tuple | dict):
        return f"a {type(value).__name__} of {len(value)} items"
    return f"{text[:50]}... ({len(text)} characters)"


def known_keys(root: type[BaseModel], loc: Loc) -> set[str]:
    """The keys the model at ``loc`` below ``root`` accepts (empty when ``loc`` is not a
    model)."""
    model: Any = root
    for part in loc:
        if isinstance(part, int) or (isinstance(part, str) and part.isdigit()):
            continue  # a list index: same element model
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return set()
        model = element_model(fields[part].annotation)
    return set(getattr(model, "model_fields", {}))


def element_model(annotation: Any) -> Any:
    """The pydantic model inside an annotation such as ``list[RobotSpec]`` (or ``None``)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = element_model(arg)
        if found is not None:
            return found
    return None
