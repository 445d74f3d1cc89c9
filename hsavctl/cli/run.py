"""``hsavctl run``: one scenario to a run directory."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors


def run(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    out: Path = typer.Option(Path("results"), "--out", "-o", help="Folder that receives <name>/."),
    set_: list[str] | None = typer.Option(None, "--set", help="Override a scenario key: KEY=VALUE "
                                             "(dotted path, list indices allowed; VALUE is YAML). Repeatable."),
    no_recording: bool = typer.Option(False, "--no-recording", help="Do not write recording.rrd."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print nothing but errors."),
) -> None:
    """Trim the vehicle, simulate the closed loop and write timeseries.parquet, recording.rrd,
    summary.json, scenario.yaml and run.log into OUT/<name>/.

    Exit codes: 0 ok; 1 the run diverged or failed (results still written); 2 invalid input."""
    with handle_errors():
        from hsavctl.api import run_to_folder

        result = run_to_folder(scenario, out, set_ or (), recording=False if no_recording else None)
    if not quiet:
        summary = result.summary
        m = summary.get("metrics", {})
        line = f"{summary['status']}: {result.scenario.name} -> {result.path}"
        if summary.get("reason"):
            line += f" ({summary['reason']})"
        typer.echo(line)
        if m:
            typer.echo("  " + headline_line(m))
    raise typer.Exit(0 if result.ok else 1)


def headline_names(metrics: dict) -> list[str]:
    """The metrics that fit the run (names of hsavctl/sim/metrics.py, each ending in its unit): for
    an axis with a command step (its overshoot is defined), the step's rise time, settling time,
    overshoot and final error; for an axis held, its largest error; then the elevator after 1 s,
    the largest throttle and the wall time of the simulation."""
    names: list[str] = []
    for axis, unit in (("altitude", "ft"), ("velocity", "ft_s")):
        overshoot = metrics.get(f"{axis}_overshoot_pct")
        if isinstance(overshoot, (int, float)) and math.isfinite(overshoot):
            names += [f"{axis}_rise_time_s", f"{axis}_settling_time_s", f"{axis}_overshoot_pct",
                      f"{axis}_final_error_{unit}"]
        else:
            names.append(f"{axis}_max_abs_error_{unit}")
    return [*names, "elevator_max_abs_after_1s_deg", "throttle_max", "wall_time_s"]


def headline_line(metrics: dict) -> str:
    """:func:`headline_names` as ``name=value``; a metric the run lacks is left out."""
    return " ".join(f"{n}={metrics[n]:.4g}" for n in headline_names(metrics)
                    if isinstance(metrics.get(n), (int, float)))


def register(app: typer.Typer) -> None:
    app.command("run")(run)
