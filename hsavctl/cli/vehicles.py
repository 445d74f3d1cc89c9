"""``hsavctl vehicles draw``: a frozen vehicle set, the samples a sweep file draws, to Parquet or CSV."""

from __future__ import annotations

from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors

vehicles_app = typer.Typer(help="Frozen vehicle sets: draw them once, fly them in any sweep or tune.",
                           no_args_is_help=True)


@vehicles_app.command("draw")
def draw(
    spec: Path = typer.Argument(..., metavar="SWEEP", help="A sweep file: its method, samples, seed and "
                                "distribution parameters (uniform, normal) say what to draw."),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help="The set to write: .parquet or .csv."),
) -> None:
    """Draw the vehicles a sweep file would fly (its distribution parameters, with its method,
    samples and seed) into a set: one row per vehicle, a 'vehicle' column, one column per
    parameter (its dotted key), and for each uncertainty.<name> its <name>_factor = 1 + value.

    'vehicles: FILE' in a sweep or a tune then flies exactly those vehicles; the grid axes and arms
    of SWEEP are not part of the set. Exit codes: 0 written; 2 invalid input."""
    with handle_errors():
        from hsavctl.errors import InputError
        from hsavctl.sweep.draws import draw_samples
        from hsavctl.sweep.expand import stream_sweep
        from hsavctl.sweep.schema import SAMPLED_METHODS
        from hsavctl.sweep.vehicle_set import FORMATS, write_vehicle_set

        if out.suffix.lower() not in FORMATS:
            raise InputError(f"--out {out}: a vehicle set is a .parquet or .csv file")
        plan, _ = stream_sweep(spec, whole=False)  # every check of `hsavctl sweep`; nothing expanded
        sweep = plan.sweep
        if sweep.vehicles is not None or sweep.method not in SAMPLED_METHODS:
            raise InputError(f"{spec}: nothing to draw: the set is drawn from the distribution parameters of a "
                             f"sampled method ({', '.join(SAMPLED_METHODS)})")
        rows = draw_samples(sweep)
        if out.exists() and not out.is_file():
            raise InputError(f"--out {out}: is a folder, not a file")
        write_vehicle_set(out, rows, metadata={"hsavctl_vehicle_set": "1", "sweep_file": str(spec),
                                               "sweep_yaml": plan.text, "method": sweep.method,
                                               "samples": str(sweep.samples), "seed": str(sweep.seed)})
    typer.echo(f"{len(rows)} vehicles ({', '.join(rows[0]) if rows else 'no parameters'}; {sweep.method}, "
               f"seed {sweep.seed}) -> {out}")


def register(app: typer.Typer) -> None:
    app.add_typer(vehicles_app, name="vehicles")
