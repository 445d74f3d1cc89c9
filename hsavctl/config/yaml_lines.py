"""YAML with line numbers: PyYAML's *safe* loader, plain data only, and the 1-based line of
every mapping key and sequence item as a map from dotted path to line, e.g.
``"controller.altitude.k1" -> 14`` and ``"commands.altitude.0.step_ft" -> 9``. The root mapping
itself is under ``""``. Every problem is a :class:`~hsavctl.errors.ScenarioError` naming a line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, NoReturn

import yaml

from hsavctl.config.messages import LineMap, join, where
from hsavctl.errors import InputError, ScenarioError
from hsavctl.io.limited import YAML_LIMIT_BYTES, read_limited

__all__ = ["LineMap", "LineLoader", "parse_yaml_text", "load_yaml_mapping", "SCENARIO_EMPTY_HINT"]

SCENARIO_EMPTY_HINT = "a scenario needs at least 'name' and 'initial'"

# A file of more nodes than this (counting every expansion of an alias) is refused, so that a
# "billion laughs" file of nested aliases cannot exhaust memory.
_MAX_NODES = 200_000

_YAML_TAG_PREFIX = "tag:yaml.org,2002:"
_SCALAR_TAGS = frozenset(_YAML_TAG_PREFIX + t for t in
                         ("null", "bool", "int", "float", "str", "binary", "timestamp"))
_SEQ_TAG = _YAML_TAG_PREFIX + "seq"
_MAP_TAG = _YAML_TAG_PREFIX + "map"
_MERGE_TAG = _YAML_TAG_PREFIX + "merge"


def _tag_text(tag: str) -> str:
    return "!!" + tag[len(_YAML_TAG_PREFIX):] if tag.startswith(_YAML_TAG_PREFIX) else tag



class LineLoader(yaml.SafeLoader):
    """PyYAML's SafeLoader that builds plain data (dict, list, str, int, float, bool, None) and a
    :data:`LineMap`, and refuses what plain data does not need: tags other than the standard scalar
    ones (``!!python/object:...``, ``!!set``, custom ``!tags``), duplicate keys, non-string keys
    and recursive aliases. Problems raise :class:`ScenarioError` naming ``display`` and a line.
    """

    def __init__(self, stream: str, *, display: str):
        super().__init__(stream)
        self.display = display
        self.lines: LineMap = {}
        self._nodes = 0

    def load_with_lines(self) -> tuple[Any, LineMap]:
        """``(data, line_map)`` of the single document; data is None for an empty document."""
        node = self.get_single_node()  # composes nodes only: no tag is constructed here
        if node is None:
            return None, self.lines
        self.lines[""] = node.start_mark.line + 1
        return self._build(node, "", frozenset()), self.lines

    def _fail(self, node: yaml.Node, path: str, text: str) -> NoReturn:
        raise ScenarioError(where(self.display, node.start_mark.line + 1, path) + text)

    def _build(self, node: yaml.Node, path: str, active: frozenset[int]) -> Any:
        self._nodes += 1
        if self._nodes > _MAX_NODES:
            self._fail(node, path, f"more than {_MAX_NODES} values (too many aliases?)")
        if isinstance(node, yaml.ScalarNode):
            return self._scalar(node, path)
        if id(node) in active:
            self._fail(node, path, "an alias refers to the mapping or list that contains it")
        active = active | {id(node)}
        if isinstance(node, yaml.SequenceNode):
            if node.tag != _SEQ_TAG:
                self._tag_not_allowed(node, path)
            out = []
            for i, item in enumerate(node.value):
                p = join(path, i)
                self.lines[p] = item.start_mark.line + 1
                out.append(self._build(item, p, active))
            return out
        if isinstance(node, yaml.MappingNode):
            if node.tag != _MAP_TAG:
                self._tag_not_allowed(node, path)
            return self._mapping(node, path, active)
        self._fail(node, path, "unsupported YAML node")  # pragma: no cover - PyYAML has no others

    def _tag_not_allowed(self, node: yaml.Node, path: str) -> NoReturn:
        raise ScenarioError(where(self.display, node.start_mark.line + 1)
                            + f"tag '{_tag_text(node.tag)}' is not allowed (only plain YAML data)")

    def _scalar(self, node: yaml.ScalarNode, path: str) -> Any:
        if node.tag not in _SCALAR_TAGS:
            self._tag_not_allowed(node, path)
        try:
            return self.construct_object(node, deep=True)
        except (yaml.YAMLError, ValueError, TypeError):  # e.g. "!!int abc", bad "!!binary"
            self._fail(node, path, f"cannot read {node.value!r} as {_tag_text(node.tag)}")

    def _key(self, key_node: yaml.Node, path: str) -> str:
        if not isinstance(key_node, yaml.ScalarNode):
            self._fail(key_node, path, "a key must be a plain string, not a mapping or list")
        key = self._scalar(key_node, path)
        if not isinstance(key, str):
            # YAML 1.1 reads `on:`/`yes:` as true and `1:` as an int; no schema key is either.
            self._fail(key_node, path, f"key {key_node.value!r} must be a string; put it in quotes")
        return key

    def _mapping(self, node: yaml.MappingNode, path: str, active: frozenset[int]) -> dict:
        first_line: dict[str, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                continue
            key = self._key(key_node, path)
            line = key_node.start_mark.line + 1
            if key in first_line:
                raise ScenarioError(where(self.display, line, join(path, key))
                                    + f"duplicate key (first set on line {first_line[key]}); keep one")
            first_line[key] = line
        # `<<: *anchor` merge keys: PyYAML puts the merged pairs first, so explicit keys win.
        self.flatten_mapping(node)
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = self._key(key_node, path)
            p = join(path, key)
            self.lines[p] = key_node.start_mark.line + 1
            out[key] = self._build(value_node, p, active)
        return out


# YAML 1.1 (PyYAML) reads 7.0e6 and 1e6 as strings: its floats need a dot and a signed exponent.
# YAML 1.2 and every reader's expectation make them numbers; so does this loader.
LineLoader.add_implicit_resolver(
    _YAML_TAG_PREFIX + "float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def parse_yaml_text(text: str, *, display: str) -> tuple[Any, LineMap]:
    """Parse one YAML document into plain data and its line map.

    Raises :class:`ScenarioError` (``<display>:<line>: YAML syntax error: ...`` and the others
    of :class:`LineLoader`).
    """
    loader = None
    try:
        loader = LineLoader(text, display=display)  # reads the stream: a NUL byte fails here
        return loader.load_with_lines()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and problem.startswith("but "):  # "expected a single document ..., but found"
            problem = f"{exc.context}, {problem}"
        if "\t" in problem or "'\\t'" in problem:
            problem += " (indent with spaces, not tabs)"
        line = mark.line + 1 if mark is not None else None
        raise ScenarioError(where(display, line) + f"YAML syntax error: {problem}") from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, max(exc.position, 0)) + 1
        raise ScenarioError(where(display, line)
                            + f"character {exc.character!r} is not allowed in YAML") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(where(display, None) + f"YAML error: {exc}") from None
    except RecursionError:
        raise ScenarioError(where(display, None) + "the YAML is nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


def load_yaml_mapping(path: Path, *, empty_hint: str = SCENARIO_EMPTY_HINT,
                      display: str | None = None) -> tuple[dict, LineMap]:
    """Read ``path`` as one YAML document whose top level is a mapping.

    Args:
        path: the file; messages name it as given (``str(path)``).
        empty_hint: what to say after "the file is empty; ".
        display: how messages name the file (default ``str(path)``).

    Returns:
        ``(data, line_map)``: the mapping as plain Python data and the 1-based line of every key
        and sequence item by dotted path.

    Raises:
        ScenarioError: missing, unreadable, non-UTF-8 or empty file, YAML syntax error, a tag that
            is not plain data, a duplicate key, or a top level that is not a mapping.
    """
    path = Path(path)
    display = str(path) if display is None else display
    try:
        raw = read_limited(path, YAML_LIMIT_BYTES, display)
    except InputError as exc:
        raise ScenarioError(str(exc)) from None
    except FileNotFoundError:
        raise ScenarioError(f"{display}: no such file") from None
    except IsADirectoryError:
        raise ScenarioError(f"{display}: is a folder, expected a YAML file") from None
    except OSError as exc:
        raise ScenarioError(f"{display}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ScenarioError(f"{display}:{line}: not UTF-8 text; save the file as UTF-8") from None
    data, lines = parse_yaml_text(text, display=display)
    if data is None:
        raise ScenarioError(f"{display}: the file is empty; {empty_hint}")
    if not isinstance(data, dict):
        kind = "list" if isinstance(data, list) else "single value"  # not shown: it may be any file's text
        raise ScenarioError(f"{display}:{lines.get('', 1)}: the top level must be a mapping "
                            f"of 'key: value' lines, got a {kind}")
    return data, lines

