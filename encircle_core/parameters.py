"""The parameter layer: constraints stated once, on the fields of plain dataclasses.

A numeric dataclass the pure functions take (:class:`~encircle_core.control.exosystems.
PlannerGains`, ...) annotates each field with its domain (``Positive``, ...). The same
annotations are the scenario's schema (:func:`section_fields` hands them to the pydantic
models of ``encircle_core/sim``) and check a dataclass built directly in Python
(:func:`check_fields`, called from ``__post_init__``): one statement of each constraint,
read by pydantic in both places (docs/architecture.md, "Configuration: one layer").
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from typing import Annotated, Any

from annotated_types import Ge, Gt
from pydantic import BaseModel, ConfigDict, ValidationError, create_model

from encircle_core.errors import ConfigError

__all__ = ["NonNegative", "Positive", "check_fields", "field_problems_of", "section_fields"]

#: A positive number (finite: every model refuses NaN and infinities).
Positive = Annotated[float, Gt(0)]
#: A number >= 0.
NonNegative = Annotated[float, Ge(0)]

_CONFIG = ConfigDict(strict=True, allow_inf_nan=False, arbitrary_types_allowed=True)


def _hints(cls: type) -> dict[str, Any]:
    """The dataclass's field annotations, constraints included (``Annotated`` kept)."""
    hints = typing.get_type_hints(cls, include_extras=True)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


def section_fields(cls: type, defaults: dict[str, Any] | None = None
                   ) -> dict[str, tuple[Any, Any]]:
    """``{name: (annotation, default)}`` of the dataclass ``cls``, for
    :func:`pydantic.create_model`: a scenario section whose keys, domains and defaults are
    the dataclass's own (``defaults`` adds or overrides defaults, e.g. the planner's
    ``version``; a field without one is required)."""
    defaults = defaults or {}
    out = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if f.name in defaults:
            default = defaults[f.name]
        elif f.default is not dataclasses.MISSING:
            default = f.default
        else:
            default = ...
        out[f.name] = (_hints(cls)[f.name], default)
    return out


@functools.cache
def _checker(cls: type) -> type[BaseModel]:
    """A pydantic model of ``cls``'s fields and constraints (built once per class)."""
    fields = {name: (hint, ...) for name, hint in _hints(cls).items()}
    return create_model(f"{cls.__name__}Check", __config__=_CONFIG, **fields)


def field_problems_of(obj: Any, owner: str) -> list[str]:
    """One line per field of the dataclass instance ``obj`` outside its annotated domain,
    each ``"<owner>.<field>: <pydantic's message> (got <value>)"``."""
    values = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.init}
    try:
        _checker(type(obj)).model_validate(values)
    except ValidationError as exc:
        lines = []
        for err in exc.errors(include_url=False):
            path = ".".join(str(p) for p in err["loc"] if not str(p).startswith("function"))
            field = path.split(".")[0]
            lines.append(f"{owner}.{field}: {err['msg'][0].lower()}{err['msg'][1:]} "
                         f"(got {values.get(field)!r})")
        return list(dict.fromkeys(lines))
    return []


def check_fields(obj: Any, owner: str, extra: list[str] | None = None) -> None:
    """Raise :class:`ConfigError` listing every problem of ``obj`` at once (its fields'
    domains, then ``extra``: the caller's checks across fields), one line each."""
    lines = field_problems_of(obj, owner) + list(extra or [])
    if lines:
        raise ConfigError("\n".join(lines))
