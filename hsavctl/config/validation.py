"""Validating plain data into a pydantic model, turning a ValidationError into one
:class:`~hsavctl.errors.ScenarioError` whose message names the file, line and dotted key and says
what is wrong in words a scenario author can act on."""

from __future__ import annotations

import difflib
import types
import typing
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeGuard, TypeVar

from pydantic import BaseModel, Discriminator, Tag, ValidationError
from pydantic.fields import FieldInfo
from pydantic_core import ErrorDetails

from hsavctl.config.messages import LineMap, line_of, num, show, under, where
from hsavctl.errors import ScenarioError

__all__ = ["validate_model"]

M = TypeVar("M", bound=BaseModel)


def _unwrap(tp: Any) -> tuple[Any, list]:
    """``(type, metadata)`` of a possibly ``Annotated`` type."""
    meta: list = []
    while typing.get_origin(tp) is typing.Annotated:
        tp, *extra = typing.get_args(tp)
        meta.extend(extra)
    return tp, meta


def _is_model(tp: Any) -> TypeGuard[type[BaseModel]]:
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
            if isinstance(m, Discriminator) or (isinstance(m, FieldInfo) and m.discriminator is not None):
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


def _required(root: type[BaseModel], loc: Sequence[Any]) -> bool:
    """Whether the field at ``loc`` has no default (its parent is a model that requires it)."""
    parent = _walk_type(root, loc[:-1]) if loc else None
    field = parent.model_fields.get(str(loc[-1])) if _is_model(parent) else None
    return field is not None and field.is_required()


def _data_path(root: type[BaseModel], loc: Sequence[Any]) -> list[str]:
    """The user's dotted path of a pydantic loc, without pydantic's union markers (a
    discriminator tag like 'dsc-nn', or a member type's name like 'int')."""
    return [str(elem) for i, elem in enumerate(loc)
            if not isinstance(_walk_type(root, loc[:i]), _Union)]


def _expected(ctx_text: str) -> str:
    """pydantic's "'a', 'b' or 'c'" as "'a', 'b', 'c'"."""
    return ctx_text.replace(" or ", ", ")


def _describe(err: ErrorDetails, root: type[BaseModel], path: list[str]) -> tuple[list[str], str]:
    """(path, text) of one pydantic error, in words a scenario author can act on."""
    kind = err["type"]
    ctx = err.get("ctx") or {}
    value = err.get("input")
    got = f", got {show(value)}"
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
    if kind == "controller_law":  # hsavctl/control/registry.py's message names the law and where
        return path, err["msg"]
    target = _walk_type(root, loc)
    if isinstance(target, _Union) and target.discriminated and kind not in ("missing",):
        if not isinstance(value, dict):
            return path, f"expected a mapping of 'key: value' lines{got}"
        key = target.key or str(ctx.get("discriminator", "kind")).strip("'")
        tags = ", ".join(repr(t) for t in target.tags())
        what = next((p for p in reversed(path) if not p.isdigit()), "the")
        if key in value:
            return [*path, key], f"unknown {what} {key} {show(value[key])}; expected one of {tags}"
        return [*path, key], f"required key missing; set it to one of {tags}"
    if kind == "finite_number":
        return path, f"must be a finite number{got}"
    bounds = {"greater_than": ("gt", "must be greater than"),
              "greater_than_equal": ("ge", "must be at least"),
              "less_than": ("lt", "must be less than"),
              "less_than_equal": ("le", "must be at most")}
    if kind in bounds:
        key, words = bounds[kind]
        return path, f"{words} {num(ctx.get(key))}{got}"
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
            return path, ("is empty; this key is required: fill in its keys" if _required(root, loc)
                          else "is empty; fill in its keys or remove it")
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



_MAPPING_KINDS = ("model_type", "model_attributes_type", "dict_type")


def _union_branches(root: type[BaseModel], errors: list[ErrorDetails]) -> list[ErrorDetails]:
    """The errors without a union member's "expected a mapping" for a value that is not one, when
    another member of that union says what is wrong with it (``weight: nan`` of ``Term | float``
    is "must be a finite number", not "expected a mapping")."""
    paths = [tuple(_data_path(root, e["loc"])) for e in errors]
    keep = []
    for err, at in zip(errors, paths, strict=True):
        scalar = not isinstance(err.get("input"), (dict, type(None)))
        if (err["type"] in _MAPPING_KINDS and scalar and len(err["loc"]) > len(at)
                and any(p == at and e is not err and e["type"] not in _MAPPING_KINDS
                        for e, p in zip(errors, paths, strict=True))):
            continue
        keep.append(err)
    return keep


def validate_model(model_cls: type[M], data: Any, *, path: Path | str, line_map: LineMap,
                   overridden: Collection[str] = (), strict: bool = True, context: dict | None = None) -> M:
    """Validate plain data into ``model_cls``, turning a ValidationError into one ScenarioError.

    Args:
        model_cls: the pydantic model (Scenario, Vehicle, a sweep model, ...).
        data: plain data, e.g. from :func:`load_yaml_mapping`.
        path: the file, as it should appear in messages.
        line_map: dotted path -> line, from :func:`load_yaml_mapping`.
        overridden: dotted paths set by ``--set``; errors at or under them name ``--set``.
        strict: pydantic strict mode (default): ``"5"`` is not a number and ``yes`` is not 1.
        context: pydantic's validation context (a scenario's ``base_dir``: where a controller law's
            file is taken from).

    Returns:
        The validated model.

    Raises:
        ScenarioError: one ``<file>:<line>: <dotted.key>: <what is wrong>`` line per problem,
            ordered by line (``--set`` ones first); ``problems`` holds the same lines.
    """
    display = str(path)
    try:
        return model_cls.model_validate(data, strict=strict, context=context)
    except ValidationError as exc:
        found = []
        for index, err in enumerate(_union_branches(model_cls, exc.errors(include_url=False))):
            at, text = _describe(err, model_cls, _data_path(model_cls, err["loc"]))
            key = ".".join(at)
            via_set = under(key, overridden) or (
                # an error about a container (say, event order) caused by a --set inside it
                key not in line_map and any(p.startswith(key + ".") for p in overridden))
            line = None if via_set else line_of(line_map, at)
            message = where(display, line, key, via_set=via_set) + text
            found.append(((0 if via_set else 1, line or 0, index), message))
        found.sort(key=lambda item: item[0])
        problems = [m for _, m in found]
        raise ScenarioError("\n".join(problems), problems=problems) from None
