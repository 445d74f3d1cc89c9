"""``KEY=VALUE`` overrides (the CLI's ``--set``, the API's ``overrides=``) applied to plain data."""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Collection, Mapping, Sequence
from typing import Any

from hsavctl.config.messages import LineMap, show, under
from hsavctl.config.yaml_lines import parse_yaml_text
from hsavctl.errors import ScenarioError

__all__ = ["Overrides", "KIND_KEY", "override_texts", "kind_first", "apply_overrides", "apply_tracked",
           "drop_lines"]

KIND_KEY = "controller.kind"
"""Setting it starts the controller block afresh: ``{kind: <value>}``, that kind's defaults."""

Overrides = Mapping[str, Any] | Sequence[str] | None
"""A mapping ``{"controller.altitude.k1": 5}`` or ``KEY=VALUE`` strings; None for none."""


def override_texts(overrides: Overrides) -> list[str]:
    """Overrides as ``KEY=VALUE`` strings, in order. A mapping's values are written as JSON (which
    is YAML), so each comes back exactly when parsed.

    Raises:
        ScenarioError: a single string (say ``"a.b=1"``) instead of a list of them.
    """
    if overrides is None:
        return []
    if isinstance(overrides, str):
        raise ScenarioError(f"overrides {overrides!r}: give a list of KEY=VALUE strings or a mapping, "
                            "not a single string")
    if isinstance(overrides, Mapping):
        return [f"{key}={json.dumps(value)}" for key, value in overrides.items()]
    return [str(text) for text in overrides]


_INDEX = re.compile(r"\[(\d+)\]")


def _key_of(text: str) -> str:
    return _INDEX.sub(r".\1", text.partition("=")[0].strip())


def kind_first(overrides: Sequence[str]) -> list[str]:
    """``overrides`` with those setting ``controller.kind`` moved to the front (the rest keep their
    order): the kind replaces the controller block, and the controller keys set beside it apply on
    top, wherever they are written in the list."""
    texts = list(overrides)
    return [t for t in texts if _key_of(t) == KIND_KEY] + [t for t in texts if _key_of(t) != KIND_KEY]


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
    for text in kind_first(overrides):
        segments, value = _override_path(text)
        if ".".join(segments) == KIND_KEY:  # the kind's defaults, not the old kind's keys
            data["controller"] = {"kind": value}
            paths.append("controller")
            continue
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
                                f"{show(cur[seg])}, not a mapping or list; set it as a whole")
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

    ``controller.kind=K`` replaces the whole controller block with ``{kind: K}`` (that kind's
    defaults); it is applied first, so the other ``controller.*`` overrides of the same list apply
    on top of it wherever they are written.

    Raises:
        ScenarioError: ``--set <text>: expected KEY=VALUE`` and other malformed overrides.
    """
    return _apply_overrides(dict(data), overrides)[0]


def apply_tracked(data: Mapping, overrides: Sequence[str]) -> tuple[dict, list[str]]:
    """``(data with overrides applied, the dotted paths they set)``; see :func:`apply_overrides`
    (``controller.kind`` counts as setting all of ``controller``)."""
    return _apply_overrides(dict(data), overrides)


def drop_lines(lines: LineMap, paths: Collection[str]) -> LineMap:
    """The line map without entries at or under an overridden path: the file's lines do not give those values."""
    return {k: v for k, v in lines.items() if not under(k, paths)}
