"""Scenario texts: YAML read into a mapping, size-, alias- and depth-capped before it is
built (a "billion laughs" document is refused, not expanded)."""

from __future__ import annotations

from typing import Any

import yaml

from encircle_core.errors import ConfigError

__all__ = ["MAX_SCENARIO_BYTES", "MAX_YAML_DEPTH", "MAX_YAML_NODES", "read_yaml_mapping"]

MAX_SCENARIO_BYTES = 128 * 1024
"""Longest scenario text accepted (a scenario of 2000 robots fits; the worst text under
it is refused in under 2 s on a 2-core machine at load 11, most of it libyaml's parse)."""
MAX_YAML_NODES = 20_000
"""Most YAML nodes a scenario may expand to, aliases followed (refuses "billion laughs";
a robot takes 8 nodes)."""
MAX_YAML_DEPTH = 32
"""Deepest nesting of YAML collections accepted (a scenario needs 4)."""
# libyaml's loader when PyYAML has it (about 5 times faster); the same documents either way.
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_yaml_mapping(text: str, origin: str) -> dict[str, Any]:
    """The mapping of a scenario text.

    Raises
    ------
    ConfigError
        For a text over :data:`MAX_SCENARIO_BYTES`, malformed YAML, a document expanding to
        more than :data:`MAX_YAML_NODES` nodes or nesting deeper than
        :data:`MAX_YAML_DEPTH`, or a document that is not a mapping (one line).
    """
    if len(text) > MAX_SCENARIO_BYTES:
        raise ConfigError(f"{origin}: the scenario is {len(text)} characters long, more "
                          f"than the {MAX_SCENARIO_BYTES} accepted")
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is not None:
            _check_node_count(node, origin)
        data = None if node is None else loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{origin}: malformed YAML{where}: {problem}") from None
    finally:
        loader.dispose()
    if not isinstance(data, dict):
        raise ConfigError(f"{origin}: a scenario is a YAML mapping, not "
                          f"{type(data).__name__}")
    return data


def _check_node_count(root: yaml.Node, origin: str) -> None:
    """Refuse a node graph that expands (aliases followed) to more than
    :data:`MAX_YAML_NODES` nodes, nests deeper than :data:`MAX_YAML_DEPTH`, or contains
    itself; iterative, linear in the distinct nodes."""
    size: dict[int, int] = {}
    busy: set[int] = set()
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 0, False)]
    while stack:
        node, depth, children_done = stack.pop()
        key = id(node)
        if children_done:
            busy.discard(key)
            size[key] = 1 + sum(size[id(k)] for k in _children(node))
            if size[key] > MAX_YAML_NODES:
                raise ConfigError(f"{origin}: the YAML expands to more than "
                                  f"{MAX_YAML_NODES} nodes (aliases followed); refused")
            continue
        if key in size:
            continue
        if key in busy:
            raise ConfigError(f"{origin}: the YAML contains itself (a recursive alias)")
        if depth > MAX_YAML_DEPTH:
            raise ConfigError(f"{origin}: the YAML nests deeper than {MAX_YAML_DEPTH} "
                              "levels; refused")
        busy.add(key)
        stack.append((node, depth, True))
        stack.extend((k, depth + 1, False) for k in _children(node) if id(k) not in size)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [x for pair in node.value for x in pair]
    return []
