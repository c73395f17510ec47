"""The ``scenario-schema`` directive: the scenario file's keys as tables, generated at build
time from the pydantic models of ``encircle_core/sim/scenario.py`` (the models are the
schema, docs/architecture.md, "Configuration: one layer"; nothing is copied by hand)."""

from __future__ import annotations

import json
import typing
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective

_BOUNDS = (("exclusiveMinimum", "> {}"), ("minimum", ">= {}"), ("exclusiveMaximum", "< {}"),
           ("maximum", "<= {}"), ("minItems", "at least {} items"),
           ("maxItems", "at most {} items"), ("minLength", "at least {} characters"))


def _anchor(name: str) -> str:
    return f"schema-{name.lower()}"


def type_text(prop: dict[str, Any]) -> str:
    """A property's JSON-schema type as reST: ``$ref`` becomes a link to its table."""
    if "$ref" in prop:
        name = prop["$ref"].rsplit("/", 1)[-1]
        return f":ref:`{name} <{_anchor(name)}>`"
    if "anyOf" in prop:
        return " or ".join(type_text(p) for p in prop["anyOf"])
    if "const" in prop:
        return f"``{json.dumps(prop['const'])}``"
    if "enum" in prop:
        return " | ".join(f"``{json.dumps(v)}``" for v in prop["enum"])
    kind = prop.get("type", "any")
    if kind == "array" and "items" in prop:
        return f"list of {type_text(prop['items'])}"
    if kind == "object" and isinstance(prop.get("additionalProperties"), dict):
        return f"mapping to {type_text(prop['additionalProperties'])}"
    return str(kind)


def constraints_text(prop: dict[str, Any]) -> str:
    """Bounds of a property (and of the alternatives of an ``anyOf``), e.g. ``> 0``."""
    parts = [fmt.format(prop[key]) for key, fmt in _BOUNDS if key in prop]
    for alt in prop.get("anyOf", []):
        parts += [fmt.format(alt[key]) for key, fmt in _BOUNDS if key in alt]
    if isinstance(prop.get("items"), dict):
        parts += [f"each {c}" for c in [constraints_text(prop["items"])] if c]
    return ", ".join(dict.fromkeys(parts))


def _cell(text: str) -> str:
    return text.replace("\n", " ").strip()


def model_classes(root: type) -> dict[str, type]:
    """The pydantic models reachable from ``root`` through its fields, by class name (the
    schema's titles)."""
    from pydantic import BaseModel

    def inner(annotation: Any) -> list[Any]:
        return [annotation, *(t for a in typing.get_args(annotation) for t in inner(a))]

    out: dict[str, type] = {}
    todo = [root]
    while todo:
        cls = todo.pop()
        if cls.__name__ not in out:
            out[cls.__name__] = cls
            todo += [t for f in cls.model_fields.values() for t in inner(f.annotation)
                     if isinstance(t, type) and issubclass(t, BaseModel)]
    return out


def _default(cls: type | None, key: str, prop: dict[str, Any]) -> str:
    """The default as the loader fills it in: the schema's, else the field's factory."""
    if "default" in prop:
        return f"``{json.dumps(prop['default'])}``"
    field = getattr(cls, "model_fields", {}).get(key)
    if field is None:
        return ""
    value = field.get_default(call_default_factory=True)
    if hasattr(value, "model_dump"):
        return "its section's defaults"
    return f"``{json.dumps(value)}``"


def model_rst(name: str, model: dict[str, Any], cls: type | None = None) -> list[str]:
    """One model as a titled reST list-table (key, type, default, constraints)."""
    required = set(model.get("required", []))
    lines = [f".. _{_anchor(name)}:", "", name, "-" * len(name), ""]
    if model.get("description"):
        lines += [" ".join(model["description"].split()), ""]
    lines += [".. list-table::", "   :header-rows: 1", "   :widths: 18 34 16 32", "",
              "   * - key", "     - type", "     - default", "     - constraints"]
    for key, prop in model.get("properties", {}).items():
        default = "required" if key in required else _default(cls, key, prop)
        lines += [f"   * - ``{key}``", f"     - {_cell(type_text(prop))}",
                  f"     - {_cell(default)}", f"     - {_cell(constraints_text(prop))}"]
    return lines + [""]


def schema_rst() -> str:
    """Every model of the scenario file, the top level first, then the sections by name."""
    from encircle_core.sim.scenario import Scenario

    schema = Scenario.model_json_schema()
    defs = schema.pop("$defs", {})
    classes = model_classes(Scenario)
    lines: list[str] = []
    for name, model in [(schema.get("title", "Scenario"), schema), *sorted(defs.items())]:
        lines += model_rst(name, model, classes.get(name))
    return "\n".join(lines)


class ScenarioSchema(SphinxDirective):
    """``.. scenario-schema::`` (no arguments): the tables of :func:`schema_rst`."""

    def run(self) -> list[nodes.Node]:
        container = nodes.section()
        container.document = self.state.document
        self.state.nested_parse(StringList(schema_rst().splitlines(), "scenario-schema"),
                                self.content_offset, container, match_titles=True)
        return list(container.children)


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_directive("scenario-schema", ScenarioSchema)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
