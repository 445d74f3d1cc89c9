"""``hsavctl envelope``: trim and linearise over an altitude x velocity x flight-path-angle grid."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors

ANNOUNCE_ABOVE_S = 30.0
"""An envelope estimated to take longer says so on stderr before it starts."""


def envelope_cmd(
    envelope_file: Path = typer.Argument(..., help="The envelope file (see scenarios/envelope/winged-cone.yaml)."),
    out: Path = typer.Option(Path("results/envelope"), "--out", help="Parent folder of the output folder <name>/."),
    workers: int = typer.Option(1, "--workers", help="Worker processes (at most one per core and per point)."),
    executor: str = typer.Option("local", "--executor", help="local (processes on this machine) or dask "
                                 "(a dask.distributed LocalCluster)."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Print the grid's size and the time it would take; "
                                 "compute and write nothing."),
) -> None:
    """Trim and linearise the vehicle at every grid point: OUT/<name>/envelope.parquet (trim, residuals,
    trimmed and why not, largest real eigenvalue, short-period roots, phugoid, right-half-plane zeros),
    beside the resolved envelope.yaml and vehicle.yaml. `hsavctl report OUT/<name>` draws heat maps.

    Exit codes: 0 written (or a dry run); 2 bad envelope file or options, or a grid that cannot fit in
    memory (nothing written)."""
    from hsavctl.cli.sweep import _duration

    with handle_errors():
        from hsavctl.analysis.grid import load_envelope
        from hsavctl.analysis.grid_run import TABLE, check_size, envelope, estimate_s, point_count
        from hsavctl.workers import worker_count

        env, vehicle = load_envelope(envelope_file)
        check_size(env, envelope_file)
        n = point_count(env)
        used = worker_count(workers, n)
        plan = (f"envelope {env.name}: {n:,} points, about {_duration(estimate_s(n, used))} on {used} "
                f"worker(s) ({executor})")
        if dry_run:
            typer.echo(plan + "; nothing computed (--dry-run)")
            return
        if estimate_s(n, used) > ANNOUNCE_ABOVE_S:
            print(plan, file=sys.stderr, flush=True)
        result = envelope(env, vehicle=vehicle, workers=workers, executor=executor, out=out)
    typer.echo(f"{n} points, {result.trimmed} trimmed, in {result.wall_time_s:.2f} s on {used} worker(s) "
               f"({executor})")
    assert result.folder is not None  # out is given: the table was written there
    typer.echo(str(result.folder / TABLE))


def register(app: typer.Typer) -> None:
    app.command("envelope")(envelope_cmd)
