"""``hsavctl falsify``: the vehicles of an uncertainty box a design fails on (docs/falsification.md)."""

from __future__ import annotations

from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors


def _print_plan(plan) -> None:
    from hsavctl.falsification.search import _seed31, baseline_point, new_es, restart_settings

    f, opt = plan.falsify, plan.falsify.optimizer
    typer.echo(f"{f.name}: base {plan.base_path}; CMA-ES with {opt.restarts} restarts, budget {opt.budget} runs, "
               f"population {plan.population}, sigma0 {opt.sigma0}, seed {opt.seed}"
               + (", stop at the first failure" if opt.stop_at_first else ""))
    typer.echo(f"baseline: {opt.budget} uniform samples of the box, seed {plan.baseline_seed}"
               if f.baseline.enabled else "baseline: off")
    typer.echo("box:  key  low  high  log")
    for name, r in f.search.items():
        typer.echo(f"  {name}  {r.low:g}  {r.high:g}  {str(r.log).lower()}")
    typer.echo("criteria (margin scale):")
    for metric, c in f.criteria.items():
        bounds = ", ".join(f"{k} {v:g}" for k, v in c.model_dump(exclude_none=True).items())
        typer.echo(f"  {metric}: {bounds} (scale {plan.scales[metric]:g})")
    s = restart_settings(plan, 0, 0, 0, 0)
    typer.echo("generation 0 candidates:")
    for x in new_es(s["x0"], s["sigma"], s["popsize"], _seed31(opt.seed, (1, 0))).ask():
        typer.echo("  " + ", ".join(f"{k}={v:.6g}" for k, v in plan.decode(x).items()))
    if f.baseline.enabled:
        typer.echo("baseline sample 0: " + ", ".join(
            f"{k}={v:.6g}" for k, v in plan.decode(baseline_point(plan.baseline_seed, 0, len(plan.names))).items()))


def _on_batch(label: str, rows: list[dict], wall_s: float) -> None:
    worst = min(rows, key=lambda r: r["margin"])
    failing = sum(1 for r in rows if r["margin"] < 0)
    typer.echo(f"{label}: {len(rows)} runs (to run {rows[-1]['run']}), smallest margin {worst['margin']:.4g}"
               f"{' (' + worst['violated'] + ')' if worst['violated'] else ''}, {failing} failing, {wall_s:.1f} s",
               err=True)


def _line(name: str, s: dict) -> str:
    first = s.get("first_failure_run")
    return (f"{name}: smallest margin {s['smallest_margin']:.6g} at run {s['run']} of {s['runs']}"
            + (f" ({s['violated']})" if s["violated"] else "")
            + (f", first failure at run {first}" if first else ", no failure"))


def register(app: typer.Typer) -> None:
    @app.command("falsify")
    def falsify_cmd(
        falsify_file: Path = typer.Argument(..., help="The falsify file (YAML; see docs/falsification.md)."),
        out: Path = typer.Option(Path("results"), "--out", help="Folder receiving <name>/."),
        workers: int | None = typer.Option(None, "--workers", help="Worker processes (default: one per core)."),
        executor: str = typer.Option("local", "--executor", help="local (processes here) or dask."),
        scheduler: str | None = typer.Option(None, "--scheduler", help="Address of a running dask scheduler."),
        resume: bool = typer.Option(False, "--resume", help="Continue a killed search (same result as an "
                                    "uninterrupted run)."),
        dry_run: bool = typer.Option(False, "--dry-run", help="Check the falsify file, print the plan and the "
                                     "first generation's candidates, run nothing."),
    ) -> None:
        """Search an uncertainty box for the vehicles a design fails on (CMA-ES with restarts, against
        uniform random sampling of the box with the same budget).

        Exit code 0 when no run in the box failed, 1 when a failing vehicle was found (worst.yaml
        flies it), 2 on bad input, 130 when interrupted (--resume continues).
        """
        with handle_errors():
            from hsavctl.falsification.plan import load_falsify

            plan = load_falsify(falsify_file)
            if dry_run:
                _print_plan(plan)
                return
            from hsavctl.falsification.run import falsify
            from hsavctl.tuning.run import make_executor

            ex = make_executor(executor, workers, scheduler)
            outcome = falsify(falsify_file, out=out, executor=ex, resume=resume, on_batch=_on_batch)
            s = outcome.summary
            typer.echo(f"{s['name']}: {s['counts']['runs']} runs -> {outcome.falsify_dir}")
            typer.echo(_line("search", s["search"]))
            if s["baseline"]:
                typer.echo(_line("baseline", s["baseline"]))
            w = s["worst"]
            typer.echo(f"worst vehicle ({w['method']} run {w['run']}, margin {w['margin']!r}): "
                       + ", ".join(f"{k}={v:.6g}" for k, v in w["vehicle"].items())
                       + f" -> {outcome.falsify_dir / s['worst']['scenario']}")
            raise typer.Exit(outcome.exit_code)
