"""Load YAML files into validated, frozen pydantic models, with errors that point at a line.

Every error is a :class:`ScenarioError` whose message is one line::

    <file>:<line>: <dotted.key>: <what is wrong>
    <file>: --set <dotted.key>: <what is wrong>        (the value came from a --set override)
    <file>: <what is wrong>                            (no line applies: missing or empty file)

The YAML is read with PyYAML's *safe* loader only; :class:`LineLoader` also records the 1-based
line of every mapping key and sequence item as a map from dotted path to line, e.g.
``"controller.altitude.k1" -> 14`` and ``"commands.altitude.0.step_ft" -> 9``. The root mapping
itself is under ``""``.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
import types
import typing
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import yaml
from pydantic import BaseModel, Discriminator, Tag, ValidationError
from pydantic.fields import FieldInfo

from hsavctl.config.schema import Scenario
from hsavctl.errors import InputError

if TYPE_CHECKING:
    from hsavctl.vehicle.params import Vehicle

__all__ = [
    "LineMap",
    "ScenarioError",
    "LineLoader",
    "load_yaml_mapping",
    "parse_yaml_text",
    "apply_overrides",
    "validate_model",
    "load_scenario",
    "load_scenario_and_vehicle",
    "resolved_yaml",
    "scenario_hash",
]

LineMap = dict[str, int]
"""Dotted path (``"commands.altitude.0.step_ft"``) -> 1-based line; ``""`` is the root mapping."""

M = TypeVar("M", bound=BaseModel)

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


class ScenarioError(InputError):
    """An invalid scenario, vehicle or other YAML input file (exit code 2).

    ``str(error)`` is the one-line message. ``problems`` holds every problem found (the message
    reports the first, by line, and counts the rest).
    """

    def __init__(self, message: str, *, problems: Sequence[str] = ()):
        super().__init__(message)
        self.problems = list(problems) or [message]


def _where(display: str, line: int | None, key: str = "", *, via_set: bool = False) -> str:
    """The ``<file>:<line>: <key>: `` prefix of a message."""
    if via_set:
        return f"{display}: --set {key}: " if key else f"{display}: --set: "
    head = f"{display}:{line}: " if line is not None else f"{display}: "
    return head + (f"{key}: " if key else "")


def _join(path: str, key: object) -> str:
    return f"{path}.{key}" if path else str(key)


def _tag_text(tag: str) -> str:
    return "!!" + tag[len(_YAML_TAG_PREFIX):] if tag.startswith(_YAML_TAG_PREFIX) else tag


# ---------------------------------------------------------------- YAML with line numbers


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

    def _fail(self, node: yaml.Node, path: str, text: str) -> None:
        raise ScenarioError(_where(self.display, node.start_mark.line + 1, path) + text)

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
                p = _join(path, i)
                self.lines[p] = item.start_mark.line + 1
                out.append(self._build(item, p, active))
            return out
        if isinstance(node, yaml.MappingNode):
            if node.tag != _MAP_TAG:
                self._tag_not_allowed(node, path)
            return self._mapping(node, path, active)
        self._fail(node, path, "unsupported YAML node")  # pragma: no cover - PyYAML has no others

    def _tag_not_allowed(self, node: yaml.Node, path: str) -> None:
        raise ScenarioError(_where(self.display, node.start_mark.line + 1)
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
                raise ScenarioError(_where(self.display, line, _join(path, key))
                                    + f"duplicate key (first set on line {first_line[key]}); keep one")
            first_line[key] = line
        # `<<: *anchor` merge keys: PyYAML puts the merged pairs first, so explicit keys win.
        self.flatten_mapping(node)
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = self._key(key_node, path)
            p = _join(path, key)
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
    loader = LineLoader(text, display=display)
    try:
        return loader.load_with_lines()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and problem.startswith("but "):  # "expected a single document ..., but found"
            problem = f"{exc.context}, {problem}"
        if "\t" in problem or "'\\t'" in problem:
            problem += " (indent with spaces, not tabs)"
        line = mark.line + 1 if mark is not None else None
        raise ScenarioError(_where(display, line) + f"YAML syntax error: {problem}") from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, max(exc.position, 0)) + 1
        raise ScenarioError(_where(display, line)
                            + f"character {exc.character!r} is not allowed in YAML") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(_where(display, None) + f"YAML error: {exc}") from None
    except RecursionError:
        raise ScenarioError(_where(display, None) + "the YAML is nested too deeply") from None
    finally:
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
        raw = path.read_bytes()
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
        kind = "list" if isinstance(data, list) else f"single value {_show(data)}"
        raise ScenarioError(f"{display}:{lines.get('', 1)}: the top level must be a mapping "
                            f"of 'key: value' lines, got a {kind}")
    return data, lines


# ---------------------------------------------------------------- --set overrides

_INDEX = re.compile(r"\[(\d+)\]")


def _override_path(text: str) -> tuple[list[str], Any]:
    """Split ``KEY=VALUE`` into the key's segments and the value parsed as (safe) YAML."""
    key, eq, value = text.partition("=")
    key = _INDEX.sub(r".\1", key.strip())  # also accept commands.altitude[0].step_ft
    if not eq or not key:
        raise ScenarioError(f"--set {text}: expected KEY=VALUE (e.g. --set controller.altitude.k1=5)")
    segments = key.split(".")
    if any(not s for s in segments):
        raise ScenarioError(f"--set {text}: empty part in the key {key!r}; write it as a.b.0.c")
    try:
        data, _ = parse_yaml_text(value, display="--set")
    except ScenarioError as exc:
        detail = re.sub(r"^--set(:\d+)?: ", "", str(exc))
        raise ScenarioError(f"--set {text}: {detail}") from None
    return segments, data


def _apply_overrides(data: dict, overrides: Sequence[str]) -> tuple[dict, list[str]]:
    data = copy.deepcopy(data)
    paths: list[str] = []
    for text in overrides:
        segments, value = _override_path(text)
        cur: Any = data
        for depth, seg in enumerate(segments):
            last = depth == len(segments) - 1
            here = ".".join(segments[:depth]) or "the top level"
            if isinstance(cur, dict):
                if last:
                    cur[seg] = value
                else:
                    if not isinstance(cur.get(seg), (dict, list)):
                        if cur.get(seg) is not None:
                            raise ScenarioError(
                                f"--set {text}: {'.'.join(segments[:depth + 1])} is "
                                f"{_show(cur[seg])}, not a mapping or list; set it as a whole")
                        # a missing level: a list if the next part is an index, else a mapping
                        cur[seg] = [] if segments[depth + 1].isdigit() else {}
                    cur = cur[seg]
            elif isinstance(cur, list):
                if not seg.isdigit():
                    raise ScenarioError(f"--set {text}: {here} is a list; "
                                        f"use an index 0..{len(cur)} instead of {seg!r}")
                index = int(seg)
                if index > len(cur):
                    raise ScenarioError(f"--set {text}: index {index} is past the end of {here} "
                                        f"({len(cur)} items); use {len(cur)} to append")
                if index == len(cur):
                    cur.append(value if last else [] if segments[depth + 1].isdigit() else {})
                elif last:
                    cur[index] = value
                if not last:
                    cur = cur[index]
            else:  # pragma: no cover - intermediate scalars are refused above
                raise ScenarioError(f"--set {text}: {here} is not a mapping or list")
        paths.append(".".join(segments))
    return data, paths


def apply_overrides(data: Mapping, overrides: Sequence[str]) -> dict:
    """A copy of ``data`` with each ``KEY=VALUE`` override applied, in order.

    KEY is a dotted path; list items are numbered from 0 (``commands.altitude.0.step_ft``).
    VALUE is parsed as safe YAML: ``5`` is an int, ``true`` a bool, ``[1, 2]`` a list and
    ``{time_s: 0, step_ft: 5}`` a mapping. Missing intermediate mappings are created; a list index
    may be at most the list's length (which appends).

    Raises:
        ScenarioError: ``--set <text>: expected KEY=VALUE`` and other malformed overrides.
    """
    return _apply_overrides(dict(data), overrides)[0]


def _drop_lines(lines: LineMap, paths: Collection[str]) -> LineMap:
    """The line map without entries at or under an overridden path: the file no longer says them."""
    return {k: v for k, v in lines.items() if not _under(k, paths)}


# ---------------------------------------------------------------- validation errors


def _num(x: Any) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        if x.is_integer() and abs(x) < 1e16:
            return str(int(x))
    return str(x)


def _show(value: Any) -> str:
    """A value as the user would recognise it from YAML."""
    if value is None:
        return "null (an empty value)"
    if isinstance(value, (bool, int, float)):
        return _num(value)
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return repr(str(value)) if hasattr(value, "isoformat") else repr(value)


def _unwrap(tp: Any) -> tuple[Any, list]:
    """``(type, metadata)`` of a possibly ``Annotated`` type."""
    meta: list = []
    while typing.get_origin(tp) is typing.Annotated:
        tp, *extra = typing.get_args(tp)
        meta.extend(extra)
    return tp, meta


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _literal_values(model: type[BaseModel], key: str) -> list:
    field = model.model_fields.get(key)
    if field is None:
        return []
    tp, _ = _unwrap(field.annotation)
    return list(typing.get_args(tp)) if typing.get_origin(tp) is typing.Literal else []


class _Union:
    """A union in the schema: its members as ``(tag or None, type)`` and its discriminator key."""

    def __init__(self, tp: Any, meta: list, field_discriminator: Any = None):
        self.members: list[tuple[Any, Any]] = []
        for arg in typing.get_args(tp):
            member, member_meta = _unwrap(arg)
            tag = next((m.tag for m in member_meta if isinstance(m, Tag)), None)
            self.members.append((tag, member))
        disc = field_discriminator
        for m in meta:
            if isinstance(m, Discriminator):
                disc = m.discriminator
            elif isinstance(m, FieldInfo) and m.discriminator is not None:
                disc = m.discriminator
        if isinstance(disc, Discriminator):
            disc = disc.discriminator
        self.key: str | None = disc if isinstance(disc, str) else None
        models = [m for _, m in self.members if _is_model(m)]
        if self.key is None and disc is not None and models:
            # a callable discriminator: the key is the Literal field all members share
            shared = set.intersection(*(set(m.model_fields) for m in models))
            self.key = next((k for k in sorted(shared) if all(_literal_values(m, k) for m in models)), None)
        self.discriminated = disc is not None

    def tags(self) -> list:
        out = []
        for tag, member in self.members:
            if tag is not None:
                out.append(tag)
            elif _is_model(member) and self.key:
                out.extend(_literal_values(member, self.key))
        return out

    def pick(self, elem: Any) -> Any:
        """The member a pydantic loc element (a tag or a member's name) stands for."""
        for tag, member in self.members:
            if elem == tag or elem == getattr(member, "__name__", None) or (
                    _is_model(member) and self.key and elem in _literal_values(member, self.key)):
                return member
        return None


def _walk_type(root: type[BaseModel], loc: Sequence[Any]) -> Any:
    """The schema type at a raw pydantic loc (union tags included): a model class, a
    :class:`_Union`, another type, or None if the loc leads outside the schema."""
    tp: Any = root
    meta: list = []
    field_disc: Any = None
    i = 0
    while True:
        tp, extra = _unwrap(tp)
        meta = meta + extra
        if typing.get_origin(tp) in (typing.Union, types.UnionType):
            args = typing.get_args(tp)
            if len(args) == 2 and type(None) in args:  # Optional[X]: no loc element of its own
                tp = next(a for a in args if a is not type(None))
                continue
            union = _Union(tp, meta, field_disc)
            if i == len(loc):
                return union
            tp = union.pick(loc[i])
        elif i == len(loc):
            return tp
        elif _is_model(tp):
            field = tp.model_fields.get(str(loc[i]))
            if field is None:
                return None
            tp, meta, field_disc = field.annotation, list(field.metadata), field.discriminator
            i += 1
            continue
        elif typing.get_origin(tp) in (list, tuple, set, frozenset, Sequence):
            args = typing.get_args(tp)
            tp = args[0] if args else None
        elif typing.get_origin(tp) in (dict, Mapping):
            args = typing.get_args(tp)
            tp = args[1] if len(args) == 2 else None
        else:
            return None
        if tp is None:
            return None
        meta, field_disc = [], None
        i += 1


def _data_path(root: type[BaseModel], loc: Sequence[Any]) -> list[str]:
    """The user's dotted path of a pydantic loc, without pydantic's union markers (a
    discriminator tag like 'dsc-nn', or a member type's name like 'int')."""
    return [str(elem) for i, elem in enumerate(loc)
            if not isinstance(_walk_type(root, loc[:i]), _Union)]


def _expected(ctx_text: str) -> str:
    """pydantic's "'a', 'b' or 'c'" as "'a', 'b', 'c'"."""
    return ctx_text.replace(" or ", ", ")


def _describe(err: dict, root: type[BaseModel], path: list[str]) -> tuple[list[str], str]:
    """(path, text) of one pydantic error, in words a scenario author can act on."""
    kind = err["type"]
    ctx = err.get("ctx") or {}
    value = err.get("input")
    got = f", got {_show(value)}"
    loc = err["loc"]
    if kind == "extra_forbidden":
        parent = _walk_type(root, loc[:-1])
        text = "unknown key"
        if _is_model(parent):
            allowed = list(parent.model_fields)
            close = difflib.get_close_matches(str(loc[-1]), allowed, n=1, cutoff=0.6)
            if close:
                text += f"; did you mean '{close[0]}'?"
            else:
                text += "; allowed keys: " + ", ".join(allowed)
        return path, text
    if kind == "missing":
        return path, "required key missing"
    target = _walk_type(root, loc)
    if isinstance(target, _Union) and target.discriminated and kind not in ("missing",):
        if not isinstance(value, dict):
            return path, f"expected a mapping of 'key: value' lines{got}"
        key = target.key or str(ctx.get("discriminator", "kind")).strip("'")
        tags = ", ".join(repr(t) for t in target.tags())
        what = next((p for p in reversed(path) if not p.isdigit()), "the")
        if key in value:
            return path + [key], f"unknown {what} {key} {_show(value[key])}; expected one of {tags}"
        return path + [key], f"required key missing; set it to one of {tags}"
    if kind == "finite_number":
        return path, f"must be a finite number{got}"
    bounds = {"greater_than": ("gt", "must be greater than"),
              "greater_than_equal": ("ge", "must be at least"),
              "less_than": ("lt", "must be less than"),
              "less_than_equal": ("le", "must be at most")}
    if kind in bounds:
        key, words = bounds[kind]
        return path, f"{words} {_num(ctx.get(key))}{got}"
    if kind in ("float_type", "float_parsing"):
        return path, f"expected a number{got}"
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return path, f"expected a whole number{got}"
    if kind in ("bool_type", "bool_parsing"):
        return path, f"expected true or false{got}"
    if kind in ("string_type",):
        return path, f"expected a string{got}; put it in quotes"
    if kind == "string_too_short":
        n = ctx.get("min_length", 1)
        return path, "must not be empty" if n == 1 else f"must be at least {n} characters{got}"
    if kind == "string_too_long":
        return path, f"must be at most {ctx.get('max_length')} characters, got {len(str(value))}"
    if kind == "string_pattern_mismatch":
        return path, f"must match the pattern {ctx.get('pattern')}{got}"
    if kind == "literal_error":
        return path, f"must be one of {_expected(str(ctx.get('expected')))}{got}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        if value is None:
            return path, "is empty; fill in its keys or remove it"
        return path, f"expected a mapping of 'key: value' lines{got}"
    if kind in ("list_type", "tuple_type"):
        return path, f"expected a list{got}"
    if kind == "too_short":
        return path, f"must have at least {ctx.get('min_length')} items, got {ctx.get('actual_length')}"
    if kind == "too_long":
        return path, f"must have at most {ctx.get('max_length')} items, got {ctx.get('actual_length')}"
    if kind == "value_error" or kind == "assertion_error":
        msg = str(err.get("msg", ""))
        for prefix in ("Value error, ", "Assertion failed, "):
            if msg.startswith(prefix):
                msg = msg[len(prefix):]
        return path, msg
    msg = str(err.get("msg", kind))
    return path, (msg[:1].lower() + msg[1:]) + got


def _line_of(lines: LineMap, path: list[str]) -> int | None:
    """The line of ``path`` or of its nearest ancestor the file states (a missing key: its parent)."""
    for n in range(len(path), -1, -1):
        line = lines.get(".".join(path[:n]))
        if line is not None:
            return line
    return None


def _under(key: str, paths: Collection[str]) -> bool:
    return any(key == p or key.startswith(p + ".") for p in paths)


def validate_model(model_cls: type[M], data: Any, *, path: Path | str, line_map: LineMap,
                   overridden: Collection[str] = (), strict: bool = True) -> M:
    """Validate plain data into ``model_cls``, turning a ValidationError into one ScenarioError.

    Args:
        model_cls: the pydantic model (Scenario, Vehicle, a sweep model, ...).
        data: plain data, e.g. from :func:`load_yaml_mapping`.
        path: the file, as it should appear in messages.
        line_map: dotted path -> line, from :func:`load_yaml_mapping`.
        overridden: dotted paths set by ``--set``; errors at or under them name ``--set``.
        strict: pydantic strict mode (default): ``"5"`` is not a number and ``yes`` is not 1.

    Returns:
        The validated model.

    Raises:
        ScenarioError: ``<file>:<line>: <dotted.key>: <what is wrong>`` for the first problem by
            line, with `` (and N more errors)`` when there are several.
    """
    display = str(path)
    try:
        return model_cls.model_validate(data, strict=strict)
    except ValidationError as exc:
        found = []
        for index, err in enumerate(exc.errors(include_url=False)):
            where, text = _describe(err, model_cls, _data_path(model_cls, err["loc"]))
            key = ".".join(where)
            via_set = _under(key, overridden) or (
                # an error about a container (say, event order) caused by a --set inside it
                key not in line_map and any(p.startswith(key + ".") for p in overridden))
            line = None if via_set else _line_of(line_map, where)
            message = _where(display, line, key, via_set=via_set) + text
            found.append(((0 if via_set else 1, line or 0, index), message))
        found.sort(key=lambda item: item[0])
        problems = [m for _, m in found]
        message = problems[0]
        if len(problems) > 1:
            more = len(problems) - 1
            message += f" (and {more} more error{'s' if more > 1 else ''})"
        raise ScenarioError(message, problems=problems) from None


# ---------------------------------------------------------------- scenarios


def _load_scenario(path: Path, overrides: Sequence[str]) -> tuple[Scenario, Vehicle]:
    from hsavctl.config.vehicles import load_vehicle  # vehicles imports this module

    path = Path(path)
    data, lines = load_yaml_mapping(path)
    data, set_paths = _apply_overrides(data, overrides)
    lines = _drop_lines(lines, set_paths)
    scenario = validate_model(Scenario, data, path=path, line_map=lines, overridden=set_paths)
    try:
        vehicle = load_vehicle(scenario.vehicle, path.parent)
    except InputError as exc:
        via_set = _under("vehicle", set_paths)
        raise ScenarioError(_where(str(path), _line_of(lines, ["vehicle"]), "vehicle",
                                   via_set=via_set) + str(exc)) from None
    scenario = _inline_tables(scenario, path, lines)
    return scenario, vehicle


def _read_csv_table(csv_path: Path) -> list[tuple[float, float]]:
    """(time, value) rows of a two-column CSV; a first row that is not numeric is a header."""
    rows: list[tuple[float, float]] = []
    text = csv_path.read_text(encoding="utf-8")
    for number, line in enumerate(text.splitlines(), start=1):
        cells = [c.strip() for c in line.split(",")]
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            if len(cells) != 2:
                raise ValueError
            t, v = float(cells[0]), float(cells[1])
        except ValueError:
            if not rows and number == 1:
                continue  # header
            raise ValueError(f"{csv_path}:{number}: expected two numbers 'time, value', got {line.strip()!r}") from None
        if not (math.isfinite(t) and math.isfinite(v)):
            raise ValueError(f"{csv_path}:{number}: values must be finite numbers, got {line.strip()!r}")
        rows.append((t, v))
    if not rows:
        raise ValueError(f"{csv_path}: no (time, value) rows")
    if any(b[0] < a[0] for a, b in zip(rows, rows[1:])):
        raise ValueError(f"{csv_path}: times must be in ascending order")
    return rows


def _inline_tables(scenario: Scenario, path: Path, lines: LineMap) -> Scenario:
    """Read each profile's ``table_csv`` (relative to the scenario file) into its ``table``, so that
    the resolved scenario saved beside the results is self-contained."""
    updates = {}
    for axis in ("altitude_profile", "velocity_profile"):
        prof = getattr(scenario.commands, axis)
        if prof.table_csv is None:
            continue
        key = f"commands.{axis}.table_csv"
        csv_path = Path(prof.table_csv)
        if not csv_path.is_absolute():
            csv_path = path.parent / csv_path
        try:
            table = _read_csv_table(csv_path)
        except FileNotFoundError:
            raise ScenarioError(_where(str(path), _line_of(lines, key.split(".")), key)
                                + f"no such file {str(csv_path)!r}") from None
        except (OSError, ValueError) as exc:
            raise ScenarioError(_where(str(path), _line_of(lines, key.split(".")), key) + str(exc)) from None
        if prof.table:
            raise ScenarioError(_where(str(path), _line_of(lines, key.split(".")), key)
                                + "give either table or table_csv, not both")
        updates[axis] = prof.model_copy(update={"table": table, "table_csv": None})
    if not updates:
        return scenario
    commands = scenario.commands.model_copy(update=updates)
    return Scenario.model_validate(scenario.model_copy(update={"commands": commands}).model_dump())


def load_scenario(path: Path, overrides: Sequence[str] = ()) -> Scenario:
    """Load, override and validate a scenario file, including that its vehicle loads.

    Args:
        path: the scenario YAML file.
        overrides: ``KEY=VALUE`` strings (the CLI's ``--set``), applied in order.

    Returns:
        The frozen :class:`~hsavctl.config.schema.Scenario`.

    Raises:
        ScenarioError: see the module docstring for the message forms.
    """
    return _load_scenario(path, overrides)[0]


def load_scenario_and_vehicle(path: Path, overrides: Sequence[str] = ()) -> tuple[Scenario, Vehicle]:
    """``(Scenario, Vehicle)`` of a scenario file; what ``hsavctl run`` needs. Raises ScenarioError."""
    return _load_scenario(path, overrides)


def resolved_yaml(scenario: BaseModel) -> str:
    """The scenario with every default filled in, as YAML in schema order."""
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml when present: ~5x faster
    return yaml.dump(scenario.model_dump(mode="json"), Dumper=dumper, sort_keys=False, allow_unicode=True)


def scenario_hash(scenario: BaseModel) -> str:
    """A 16-hex-digit (64-bit) id of the resolved scenario.

    The first 16 hex digits of the SHA-256 of the canonical JSON of ``model_dump(mode="json")``
    (sorted keys, no whitespace). Defaults are filled in and numbers normalised (``10`` and
    ``10.0`` of a float field hash alike), so formatting, comments, key order and spelled-out
    defaults do not change it. It covers the scenario only, not the vehicle file's contents.
    """
    canonical = json.dumps(scenario.model_dump(mode="json"), sort_keys=True,
                           separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(canonical.encode("ascii")).hexdigest()[:16]
