"""``hsavctl run``: one scenario to a run directory."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import List, Optional

import typer

from hsavctl.cli.common import handle_errors


def run(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    out: Path = typer.Option(Path("results"), "--out", "-o", help="Folder that receives <name>/."),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="Override a scenario key: KEY=VALUE "
                                             "(dotted path, list indices allowed; VALUE is YAML). Repeatable."),
    no_recording: bool = typer.Option(False, "--no-recording", help="Do not write recording.rrd."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print nothing but errors."),
) -> None:
    """Trim the vehicle, simulate the closed loop and write timeseries.parquet, recording.rrd,
    summary.json, scenario.yaml and run.log into OUT/<name>/.

    Exit codes: 0 ok; 1 the run diverged or failed (results still written); 2 invalid input."""
    with handle_errors():
        from hsavctl.io.recording_worker import RecordingWriter

        # Started first: it imports rerun on the other core while this process works.
        with (contextlib.nullcontext() if no_recording else RecordingWriter()) as writer:
            from hsavctl.api import load_scenario, simulate, vehicle_of
            from hsavctl.errors import InputError, TrimError
            from hsavctl.io.run_folder import check_replaceable
            from hsavctl.runner import exit_code, write_run

            scen = load_scenario(scenario, set_ or ())
            check_replaceable(Path(out) / scen.name)  # before the run: what is there and not ours stays
            try:
                result = simulate(scen, vehicle_of(scen))
            except TrimError as exc:  # no trim at the initial condition: invalid input, nothing written
                raise InputError(f"{scenario}: initial: {exc}") from None
            where = write_run(result, out, recording=False if no_recording else None, recording_writer=writer)
        summary = result.summary
        code = exit_code(summary)
    if not quiet:
        m = summary.get("metrics", {})
        line = f"{summary['status']}: {scen.name} -> {where}"
        if summary.get("reason"):
            line += f" ({summary['reason']})"
        typer.echo(line)
        if m:
            typer.echo("  " + headline_line(m))
    raise typer.Exit(code)


def headline_line(metrics: dict) -> str:
    """The headline metrics of the registry (hsavctl/sim/metrics.py; each name ends in its unit) as
    ``name=value``, then the wall time of the simulation; a metric the run lacks is left out."""
    from hsavctl.sim.metrics import headline_metrics

    names = [*headline_metrics(), "wall_time_s"]
    return " ".join(f"{n}={metrics[n]:.4g}" for n in names if isinstance(metrics.get(n), (int, float)))


def register(app: typer.Typer) -> None:
    app.command("run")(run)
