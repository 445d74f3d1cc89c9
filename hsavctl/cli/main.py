"""``hsavctl``: the typer application. Each command lives in its own module with ``register(app)``;
heavy libraries are imported inside the commands so that ``hsavctl --help`` stays fast."""

from __future__ import annotations

import importlib

import typer

from hsavctl import __version__

app = typer.Typer(
    name="hsavctl",
    help="Simulate and study the DSC + RBF-network controller of the winged-cone hypersonic vehicle.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

COMMAND_MODULES = ("run", "trim", "validate", "inspect", "view", "sweep", "report",
                   "linearize", "envelope", "tune", "falsify")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hsavctl {__version__}")
        raise typer.Exit()


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """hsavctl: scenarios in YAML, closed-loop runs to Parquet and Rerun, sweeps."""


for _name in COMMAND_MODULES:
    try:
        _mod = importlib.import_module(f"hsavctl.cli.{_name}")
    except ModuleNotFoundError as exc:  # a command not written yet
        if exc.name != f"hsavctl.cli.{_name}":
            raise
        continue
    _mod.register(app)
