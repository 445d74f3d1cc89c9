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
                   "linearize", "envelope", "tune", "vehicles", "falsify")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hsavctl {__version__}")
        raise typer.Exit()


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit."),
          verbose: int = typer.Option(0, "--verbose", "-v", count=True,
                                      help="Log more on stderr: -v the events (INFO), -vv DEBUG."),
          quiet: bool = typer.Option(False, "--quiet", "-q", help="Log only errors on stderr."),
          log_level: str | None = typer.Option(None, "--log-level", help="Log level on stderr: DEBUG, INFO, "
                                                  "WARNING (the default), ERROR or CRITICAL; overrides -v and -q."),
          log_format: str = typer.Option("text", "--log-format", help="Log records as text, or json: one JSON "
                                         "object per line (for CI log collectors).")) -> None:
    """hsavctl: scenarios in YAML, closed-loop runs to Parquet and Rerun, sweeps."""
    from hsavctl import logs

    level = log_level.upper() if log_level else ("ERROR" if quiet else ("WARNING", "INFO", "DEBUG")[min(verbose, 2)])
    if level not in logs.LEVELS:
        raise typer.BadParameter(f"{log_level!r}: expected one of {', '.join(logs.LEVELS)}", param_hint="--log-level")
    if log_format not in logs.FORMATS:
        raise typer.BadParameter(f"{log_format!r}: expected text or json", param_hint="--log-format")
    logs.configure(level, log_format)


for _name in COMMAND_MODULES:
    importlib.import_module(f"hsavctl.cli.{_name}").register(app)
