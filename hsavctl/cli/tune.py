"""``hsavctl tune``: controller gains tuned by CMA-ES over uncertain vehicles (docs/tuning.md)."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors


def _print_plan(plan) -> None:
    from hsavctl.cli.inspect import human_size
    from hsavctl.tuning.memory import estimate_tune_bytes, peak_bytes
    from hsavctl.tuning.search import _new_es

    t = plan.tune
    per_gen = t.optimizer.population * t.vehicles.per_generation
    total = per_gen * t.optimizer.generations
    typer.echo(f"{t.name}: base {plan.base_path}; CMA-ES population {t.optimizer.population} x "
               f"{t.optimizer.generations} generations, sigma0 {t.optimizer.sigma0}, seed {t.optimizer.seed}")
    typer.echo(f"vehicles: {t.vehicles.per_generation} per generation (seed {t.vehicles.seed}) drawn from "
               + ", ".join(t.vehicles.parameters))
    typer.echo(f"runs: {per_gen} per generation, {total} in the search (at most), "
               f"+ 2 x {t.validation.vehicles} validation runs (seed {t.validation.seed})")
    parts = estimate_tune_bytes(t, plan.scenario(plan.start))
    peak = peak_bytes(parts)
    typer.echo(f"memory: about {human_size(peak)} at once (a generation {human_size(parts['generation'])}, the history "
               f"{human_size(parts['history'])}, a validation sweep {human_size(parts['validation'])})")
    typer.echo("parameter  low  high  log  start")
    for name, g in t.parameters.items():
        typer.echo(f"  {name}  {g.low:g}  {g.high:g}  {str(g.log).lower()}  {plan.start[name]:g}")
    typer.echo("generation 0 candidates:")
    for x in _new_es(plan).ask():
        typer.echo("  " + ", ".join(f"{k}={v:.6g}" for k, v in plan.decode(x).items()))


def _on_generation(total: int):
    def report(g: int, rows: list[dict], wall_s: float) -> None:
        best = min(rows, key=lambda r: r["cost"] if math.isfinite(r["cost"]) else math.inf)
        typer.echo(f"generation {g} of 0-{total - 1}: best cost {best['cost']:.4g} (pass rate "
                   f"{100 * best['pass_rate']:.0f} %), median pass rate "
                   f"{100 * sorted(r['pass_rate'] for r in rows)[len(rows) // 2]:.0f} %, "
                   f"sigma {rows[0]['cma_sigma']:.3g}, {wall_s:.1f} s", err=True)
    return report


def register(app: typer.Typer) -> None:
    @app.command("tune")
    def tune_cmd(
        tune_file: Path = typer.Argument(..., help="The tune file (YAML; see docs/tuning.md)."),
        out: Path = typer.Option(Path("results"), "--out", help="Folder receiving <tune name>/."),
        workers: int | None = typer.Option(None, "--workers", help="Worker processes (default: one per core)."),
        executor: str = typer.Option("local", "--executor", help="local (processes here) or dask."),
        scheduler: str | None = typer.Option(None, "--scheduler", help="Address of a running dask scheduler."),
        resume: bool = typer.Option(False, "--resume", help="Continue a killed tune from its last finished "
                                    "generation (same result as an uninterrupted run)."),
        dry_run: bool = typer.Option(False, "--dry-run", help="Check the tune file, print the plan and the "
                                     "first generation's candidates, run nothing."),
    ) -> None:
        """Tune controller gains with CMA-ES over uncertain vehicles; validate the best on fresh ones.

        Exit code 0 when the best gains reach validation.require_pass_rate on the validation
        vehicles, 1 when not, 2 on bad input, 130 when interrupted (--resume continues).
        """
        with handle_errors():
            from hsavctl.tuning.plan import load_tune

            plan = load_tune(tune_file)
            if dry_run:
                _print_plan(plan)
                return
            from hsavctl.sweep.executors import close_executor
            from hsavctl.tuning.run import make_executor, tune

            ex = make_executor(executor, workers, scheduler)
            try:
                outcome = tune(tune_file, out=out, executor=ex, resume=resume,
                               on_generation=_on_generation(plan.tune.optimizer.generations))
            finally:
                close_executor(ex)  # the workers kept alive across the generations
            s = outcome.summary
            best = s["best"]
            typer.echo(f"{s['name']}: {s['generations']} generations, {s['counts']['runs']} runs, "
                       f"best cost {best['cost']:.4g} (generation {best['generation']}) -> {outcome.tune_dir}")
            typer.echo("best gains: " + ", ".join(f"{k}={v:.6g}" for k, v in best["gains"].items()))
            for name in ("base", "best"):
                v = s["validation"].get(name)
                if v:
                    lo, hi = v["pass_rate_wilson_95"]
                    typer.echo(f"validation {name}: {v['passed']}/{v['runs']} pass = {100 * v['pass_rate']:.1f} % "
                               f"(Wilson 95 %: {100 * lo:.1f}-{100 * hi:.1f} %), {v['diverged']} diverged")
            if outcome.exit_code:
                typer.echo(f"the best gains pass on less than the required {100 * s['require_pass_rate']:.0f} % "
                           "of the validation vehicles", err=True)
            raise typer.Exit(outcome.exit_code)
