"""``hsavctl validate`` (check input files without running anything) and ``hsavctl schema``
(the JSON Schema of a file kind, for editors).

Other file kinds plug in here: a module registers a validator in :data:`KIND_VALIDATORS` (and a
model in :data:`SCHEMA_MODELS`), and :func:`detect_kind` routes files to it. A sweep file is
recognised by its top-level ``base:`` key once ``KIND_VALIDATORS["sweep"]`` exists.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import typer

from hsavctl.cli.common import handle_errors
from hsavctl.errors import InputError


def _validate_scenario(path: Path) -> Any:
    from hsavctl.api import load_scenario

    return load_scenario(path)


KIND_VALIDATORS: dict[str, Callable[[Path], Any]] = {"scenario": _validate_scenario}
"""File kind -> function that loads and validates a file of that kind, raising InputError with
the one-line message. Register another kind with ``KIND_VALIDATORS["sweep"] = load_sweep``."""

SCHEMA_MODELS: dict[str, str] = {
    "scenario": "hsavctl.config.schema:Scenario",
    "vehicle": "hsavctl.vehicle.params:Vehicle",
}
"""File kind -> ``"module:Model"`` whose JSON Schema ``hsavctl schema --kind`` prints (imported
only when asked, so that ``hsavctl --help`` stays fast)."""

_KIND_MARKERS: dict[str, str] = {"sweep": "base"}
"""A top-level key that marks a file as another kind than a scenario."""


def detect_kind(data: Mapping) -> str:
    """The kind of a parsed file: the first kind whose marker key is at the top level and whose
    validator is registered (a ``base:`` key means a sweep), otherwise ``"scenario"``."""
    for kind, key in _KIND_MARKERS.items():
        if key in data and kind in KIND_VALIDATORS:
            return kind
    return "scenario"


def validate_file(path: Path) -> str:
    """Validate one input file by its kind; return the kind. Raises InputError."""
    from hsavctl.config.loader import load_yaml_mapping

    data, _ = load_yaml_mapping(path)
    kind = detect_kind(data)
    KIND_VALIDATORS[kind](path)
    return kind


def schema_of(kind: str) -> dict:
    """The JSON Schema of a file kind. Raises InputError for an unknown kind."""
    target = SCHEMA_MODELS.get(kind)
    if target is None:
        kinds = ", ".join(f"'{k}'" for k in SCHEMA_MODELS)
        raise InputError(f"--kind {kind}: unknown kind; expected one of {kinds}")
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name).model_json_schema()


def register(app: typer.Typer) -> None:
    @app.command("validate")
    def validate(
        files: list[Path] = typer.Argument(..., metavar="FILE", show_default=False,
                                          help="Scenario YAML files to check."),
    ) -> None:
        """Check scenario files (schema, ranges, vehicle) without running them.

        Prints 'ok  FILE' for each valid file and an error line per problem of each invalid file; exits 2 if
        any file is invalid.
        """
        with handle_errors():
            bad = 0
            for path in files:
                try:
                    validate_file(path)
                except InputError as exc:
                    typer.echo("\n".join(f"error: {line}" for line in str(exc).splitlines()), err=True)
                    bad += 1
                else:
                    typer.echo(f"ok  {path}")
            if bad:
                raise typer.Exit(2)

    @app.command("schema")
    def schema(
        kind: str = typer.Option("scenario", "--kind", help="File kind: scenario, vehicle or sweep."),
        out: Path | None = typer.Option(None, "--out", metavar="FILE", dir_okay=False,
                                        help="Write the schema to FILE instead of printing it."),
    ) -> None:
        """Print the JSON Schema of scenario (or vehicle) files, for editor completion and checks."""
        with handle_errors():
            text = json.dumps(schema_of(kind), indent=2) + "\n"
            if out is None:
                typer.echo(text, nl=False)
                return
            try:
                out.write_text(text, encoding="utf-8")
            except OSError as exc:
                raise InputError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
            typer.echo(f"wrote {out}", err=True)
