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
import math
import numbers
import typing
from collections.abc import Callable, Mapping
from typing import Annotated, Any

from annotated_types import Ge, Gt, Le, Lt
from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError, create_model

from encircle_core.errors import ConfigError

__all__ = ["NUMPY_INTEGERS", "Count", "NonNegative", "NonNegativeInteger", "OpenProbability",
           "Positive", "Probability", "RightAngle", "UnitInterval", "check_fields",
           "field_problems_of", "finite_numbers", "section_fields"]


def _plain_integer(value: Any) -> Any:
    """A numpy integer as the Python int it holds (a bool stays a bool, which an integer
    field refuses); anything else unchanged."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool | int):
        return int(value)
    return value


#: A positive number (finite: every model refuses NaN and infinities).
Positive = Annotated[float, Gt(0)]
#: A number >= 0.
NonNegative = Annotated[float, Ge(0)]
#: The last annotation of an integer field: a numpy integer counts (a bool or a float does
#: not). Last, so that the bounds before it stay the schema's ``minimum``.
NUMPY_INTEGERS = BeforeValidator(_plain_integer)
#: An integer >= 0.
NonNegativeInteger = Annotated[int, Ge(0), NUMPY_INTEGERS]
#: An integer >= 1 (a number of scans, beams, hits).
Count = Annotated[int, Ge(1), NUMPY_INTEGERS]
#: A probability in [0, 1) (certain failure excluded).
Probability = Annotated[float, Ge(0), Lt(1)]
#: A probability in (0, 1).
OpenProbability = Annotated[float, Gt(0), Lt(1)]
#: A number in [0, 1].
UnitInterval = Annotated[float, Ge(0), Le(1)]
#: An angle in (0, pi/2] [rad] (an incidence off a face's normal).
RightAngle = Annotated[float, Gt(0), Le(math.pi / 2)]

_CONFIG = ConfigDict(strict=True, allow_inf_nan=False, arbitrary_types_allowed=True)


def _hints(cls: type) -> dict[str, Any]:
    """The dataclass's field annotations, constraints included (``Annotated`` kept)."""
    hints = typing.get_type_hints(cls, include_extras=True)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


def section_fields(cls: type, defaults: dict[str, Any] | None = None, *,
                   keys: Mapping[str, str] | None = None, optional: bool = False
                   ) -> dict[str, tuple[Any, Any]]:
    """``{key: (annotation, default)}`` of the dataclass ``cls``, for
    :func:`pydantic.create_model`: a scenario section whose keys, domains and defaults are
    the dataclass's own (``defaults`` adds or overrides defaults, e.g. the planner's
    ``version``; a field without one is required).

    ``keys`` (``{key: field}``, in the section's order) takes some fields only, under a
    key of the section's own (the odometry's ``rel_xy`` is ``odo_rel_xy``); ``optional``
    makes every key ``None`` by default, which means the dataclass default (a sensing
    section names only what it changes)."""
    defaults = defaults or {}
    hints = _hints(cls)
    by_name = {f.name: f for f in dataclasses.fields(cls) if f.init}
    out = {}
    for key, name in (keys or {n: n for n in by_name}).items():
        f = by_name[name]
        if optional:
            out[key] = (hints[name] | None, None)
            continue
        if name in defaults:
            default = defaults[name]
        elif f.default is not dataclasses.MISSING:
            default = f.default
        else:
            default = ...
        out[key] = (hints[name], default)
    return out


@functools.cache
def _checker(cls: type) -> type[BaseModel]:
    """A pydantic model of ``cls``'s fields and constraints (built once per class)."""
    fields = {name: (hint, ...) for name, hint in _hints(cls).items()}
    return create_model(f"{cls.__name__}Check", __config__=_CONFIG, **fields)


def field_problems_of(obj: Any, owner: str, *, invalid: set[str] | None = None
                      ) -> list[str]:
    """One line per field of the dataclass instance ``obj`` outside its annotated domain,
    each ``"<owner>.<field>: <pydantic's message> (got <value>)"``; the names of those
    fields are added to ``invalid`` when it is given."""
    values = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.init}
    try:
        _checker(type(obj)).model_validate(values)
    except ValidationError as exc:
        lines = []
        for err in exc.errors(include_url=False):
            path = ".".join(str(p) for p in err["loc"] if not str(p).startswith("function"))
            field = path.split(".")[0]
            if invalid is not None:
                invalid.add(field)
            lines.append(f"{owner}.{field}: {err['msg'][0].lower()}{err['msg'][1:]} "
                         f"(got {values.get(field)!r})")
        return list(dict.fromkeys(lines))
    return []


def finite_numbers(*values: Any) -> bool:
    """Whether every value is a finite real number (a rule across fields reads only these;
    the field checks report the others)."""
    return all(isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
               for v in values)


def check_fields(obj: Any, owner: str, extra: list[str] | None = None, *,
                 rule: Callable[[Mapping[str, Any], str], list[str]] | None = None) -> None:
    """Raise :class:`ConfigError` listing every problem of ``obj`` at once, one line each:
    its fields' domains, then ``rule``'s lines (the class's rule across fields, given the
    valid fields only, as the scenario's pass skips a value a field error reports), then
    ``extra``."""
    invalid: set[str] = set()
    lines = field_problems_of(obj, owner, invalid=invalid)
    if rule is not None:
        lines += rule({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)
                       if f.init and f.name not in invalid}, owner)
    lines += list(extra or [])
    if lines:
        raise ConfigError("\n".join(lines))
