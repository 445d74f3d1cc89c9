"""``hsavctl sweep`` (many runs of one scenario from a sweep file) and ``hsavctl summarize``."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors
from hsavctl.errors import InputError

EXECUTORS = ("local", "dask")
LOG_EVERY_S = 10.0  # plain progress lines (not a terminal): at most this often, and at the end


def _validate_sweep(path: Path):
    from hsavctl.sweep.expand import load_sweep

    return load_sweep(path)


# ---------------------------------------------------------------- progress


def _duration(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "?"
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class _PlainProgress:
    """Periodic log lines on stderr, for CI logs."""

    def __init__(self, name: str):
        self.name = name
        self.last = -math.inf

    def __call__(self, p) -> None:
        now = time.monotonic()
        if p.done < p.total and now - self.last < LOG_EVERY_S:
            return
        self.last = now
        finished = p.done == p.total
        when = (f"finished in {_duration(p.elapsed_s)}" if finished else "starting" if p.computed == 0
                else f"{_duration(p.remaining_s)} left")
        typer.echo(f"sweep {self.name}: {p.done}/{p.total} done ({p.ok} ok, {p.diverged} diverged, "
                   f"{p.failed} failed; {p.reused} reused), {p.rate_per_s:.2f} runs/s, {when}", err=True)

    def close(self) -> None:
        pass


class _RichProgress:
    """A progress bar on the terminal: done, diverged/failed, rate, time left."""

    def __init__(self, name: str):
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TaskID, TextColumn, TimeRemainingColumn

        self.bar = Progress(TextColumn(f"[bold]{name}"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("{task.fields[counts]}"), TextColumn("{task.fields[rate]}"),
                            TimeRemainingColumn(), console=Console(stderr=True), transient=False)
        self.task: TaskID | None = None

    def __call__(self, p) -> None:
        counts = f"[red]{p.failed} failed[/] [yellow]{p.diverged} diverged[/]"
        rate = f"{p.rate_per_s:.2f} runs/s"
        if self.task is None:
            self.bar.start()
            self.task = self.bar.add_task("runs", total=p.total, completed=p.done, counts=counts, rate=rate)
        else:
            self.bar.update(self.task, completed=p.done, counts=counts, rate=rate)

    def close(self) -> None:
        if self.task is not None:
            self.bar.stop()
            self.task = None


def _progress(name: str, quiet: bool):
    if quiet:
        return None
    return _RichProgress(name) if sys.stderr.isatty() else _PlainProgress(name)


# ---------------------------------------------------------------- sweep


def _console(stderr: bool = False):
    """A rich console; off a terminal, wide enough that no table column is cut."""
    from rich.console import Console

    tty = (sys.stderr if stderr else sys.stdout).isatty()
    return Console(stderr=stderr, highlight=False, soft_wrap=True, width=None if tty else 10_000)


def _print_plan(plan, console) -> None:
    from rich.table import Table

    dup = plan.requested - len(plan.runs)
    arms = f", {len(plan.arm_names)} arms ({', '.join(plan.arm_names)})" if plan.arm_names else ""
    console.print(f"{plan.sweep.name}: {plan.unique_runs} runs ({plan.requested} requested, {dup} duplicate"
                  f"{'' if dup == 1 else 's'} removed){arms}, method {plan.sweep.method}, seed {plan.sweep.seed}, "
                  f"base {plan.base_path}")
    table = Table(box=None, show_edge=False, pad_edge=False)
    arm_col = ["arm"] if plan.arm_names else []
    for col in ("index", "sample", *arm_col, "run_id", *plan.parameter_names):
        table.add_column(col, justify="right" if col in ("index", "sample") else "left")
    for run in plan.runs:
        table.add_row(str(run.index), "" if run.sample is None else str(run.sample),
                      *([run.arm] if arm_col else []), run.run_id, *(_fmt(v) for v in run.values.values()))
    console.print(table)


STREAM_ABOVE = 1000  # a dry run of more runs prints each as it is validated, not one table at the end


def _dry_run(path: Path, console) -> None:
    from hsavctl.sweep.expand import load_sweep, stream_sweep
    from hsavctl.sweep.memory import expansion_size

    plan, specs = stream_sweep(path, whole=False)  # printed as it goes: only the expansion is held
    requested = expansion_size(plan.sweep, len(plan.vehicle_set) if plan.vehicle_set else None)
    if requested <= STREAM_ABOVE:
        _print_plan(load_sweep(path), console)
        return
    typer.echo(f"{plan.sweep.name}: {requested} requested, method {plan.sweep.method}, seed {plan.sweep.seed}, "
               f"base {plan.base_path}; each run as it is validated:")
    arm_col = ["arm"] if plan.arm_names else []
    typer.echo("\t".join(("index", "sample", *arm_col, "run_id", *plan.parameter_names)))
    seen: set[tuple] = set()
    for spec, _ in specs:
        if (spec.arm, spec.run_id) in seen:
            continue
        seen.add((spec.arm, spec.run_id))
        typer.echo("\t".join((str(spec.index), "" if spec.sample is None else str(spec.sample),
                              *([spec.arm] if arm_col else []), spec.run_id, *(_fmt(v) for v in spec.values.values()))))
    typer.echo(f"{plan.sweep.name}: {len(seen)} runs ({requested} requested, {requested - len(seen)} duplicates "
               "removed)")


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def sweep(
    sweep_file: Path = typer.Argument(..., metavar="SWEEP", help="Sweep YAML file."),
    out: Path = typer.Option(Path("results"), "--out", "-o", metavar="DIR", help="Folder that receives <sweep>/."),
    workers: int | None = typer.Option(None, "--workers", "-j", metavar="N",
                                          help="Worker processes (default: the number of CPUs)."),
    executor: str = typer.Option("local", "--executor", help="local: a process pool on this machine; "
                                 "dask: dask.distributed."),
    scheduler: str | None = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                            help="With --executor dask: connect to this scheduler "
                                            "(tcp://host:8786) instead of starting a LocalCluster."),
    resume: bool = typer.Option(False, "--resume", help="Keep complete runs of an earlier, interrupted "
                                "sweep into the same folder and run only the rest."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Print the runs that would be made; run and write nothing."),
    no_recording: bool = typer.Option(False, "--no-recording", help="Do not write recording.rrd in any run."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress; print only the result line."),
    junit: Path | None = typer.Option(None, "--junit", metavar="FILE",
                                         help="Also write a JUnit XML file: a test case per run, each violated "
                                              "criterion a failure."),
    summary_md: Path | None = typer.Option(None, "--summary-md", metavar="FILE",
                                              help="Also write a Markdown summary (pass rates, gates, worst runs), "
                                                   "e.g. to $GITHUB_STEP_SUMMARY."),
) -> None:
    """Run a sweep: many runs of a base scenario with keys varied (grid, random, monte-carlo, sobol,
    latin-hypercube), each judged by the sweep's criteria.

    Writes DIR/<sweep>/runs/<run_id>/ (one run directory per unique run; run_id is the hash of the
    resolved scenario), DIR/<sweep>/summary.parquet (one row per run) and manifest.json.

    With arms, every arm flies every point (the same vehicles) and each arm is judged on its own.

    Exit codes: 0 every gate is met; 1 a pass rate (of the sweep, or of an arm) is below
    require_pass_rate; 3 the paired gate (require: {better: A, than: B}) is not met; 4 both;
    2 invalid input; 130 interrupted (finished runs are kept: run again with --resume)."""
    console = _console()
    with handle_errors():
        from hsavctl.api import run_sweep
        from hsavctl.sweep.executors import SweepInterrupted
        from hsavctl.sweep.expand import load_sweep

        if executor not in EXECUTORS:
            raise InputError(f"--executor {executor}: expected one of {', '.join(EXECUTORS)}")
        if scheduler is not None and executor != "dask":
            raise InputError("--scheduler needs --executor dask")
        from hsavctl.workers import worker_count

        n = worker_count(workers)
        from hsavctl.sweep.ci import check_output_file, write_ci_files

        check_output_file(junit, "--junit")
        check_output_file(summary_md, "--summary-md")
        if dry_run:
            _dry_run(sweep_file, console)
            return
        plan = load_sweep(sweep_file)
        progress = _progress(plan.sweep.name, quiet)
        try:
            results = run_sweep(plan, out, workers=n, executor=executor, scheduler=scheduler, resume=resume,
                                recording=False if no_recording else None, on_progress=progress)
        except SweepInterrupted as exc:
            progress is not None and progress.close()
            typer.echo(str(exc), err=True)
            raise typer.Exit(exc.exit_code) from None
        finally:
            if progress is not None:
                progress.close()
        write_ci_files(results, junit=junit, summary_md=summary_md)
    _headline(results, plan.sweep.name)


def _counts(by_status: dict, reused: int | None = None) -> str:
    tail = f"; {reused} reused" if reused is not None else ""
    return (f"{by_status.get('ok', 0)} ok, {by_status.get('diverged', 0)} diverged, "
            f"{by_status.get('failed', 0)} failed{tail}")


def _stopped_line(manifest: dict) -> None:
    stopped = manifest.get("stopped") or {}
    if stopped.get("early"):
        typer.echo(f"  stopped early after {stopped['points_judged']} of {stopped['points']} "
                   f"{'points' if manifest.get('arms') else 'runs'}: {stopped['why']}")


def _headline(results, name: str) -> None:
    """The result of a finished sweep: one line without arms, a line per arm and per gate with them;
    exits with the gates' code (:func:`hsavctl.sweep.arms.exit_code`)."""
    from hsavctl.sweep.arms import exit_code, gate_text

    manifest = results.manifest
    counts = manifest["counts"]
    gates = results.gates()
    code = exit_code(gates)
    word = "passed" if code == 0 else "FAILED"
    if not results.arms:
        rate = results.pass_rate()
        lo, hi = rate.interval_95
        need = next((g for g in gates if g.kind == "pass_rate"), None)
        verdict = "" if need is None else f" {'>=' if need.met else '<'} required {need.required:.1%}"
        typer.echo(f"{word}: {name}: {rate.runs} runs ({_counts(counts, counts['reused'])}), pass rate "
                   f"{rate.rate:.1%} (95% CI {lo:.1%}-{hi:.1%}){verdict} -> {results.path}")
        _stopped_line(manifest)
        raise typer.Exit(code)
    typer.echo(f"{word}: {name}: {counts['runs']} runs in {len(results.arms)} arms on common vehicles "
               f"({_counts(counts, counts['reused'])}) -> {results.path}")
    _stopped_line(manifest)
    by_arm = {g.arm: g for g in gates if g.kind == "pass_rate"}
    for r in results.per_arm():
        lo, hi = r.passed.interval_95
        g = by_arm.get(r.arm)
        verdict = "" if g is None else f" {'>=' if g.met else '<'} required {g.required:.1%}"
        typer.echo(f"  {r.arm}: {r.runs} runs ({_counts(r.by_status)}), pass rate {r.passed.value:.1%} "
                   f"(95% CI {lo:.1%}-{hi:.1%}){verdict}")
    for g in gates:
        if g.kind == "paired":
            typer.echo(f"  gate {'met' if g.met else 'NOT met'}: {gate_text(g)}")
    raise typer.Exit(code)


# ---------------------------------------------------------------- summarize


def _num(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4g}"


def summarize(
    sweep_dir: Path = typer.Argument(..., metavar="DIR", help="A finished sweep's folder (DIR/<sweep>)."),
    worst: int = typer.Option(5, "--worst", min=0, metavar="N", help="How many of the worst runs to list."),
) -> None:
    """Print a finished sweep's summary: runs by status, pass rate with its Wilson 95% interval,
    each metric's distribution (min, p5, median, p95, max) and the worst runs with their parameters."""
    with handle_errors():
        from rich.table import Table

        from hsavctl.sim.metrics import unit_text
        from hsavctl.sweep.summary import load_report

        report = load_report(sweep_dir, worst=worst)
    console = _console()
    counts = ", ".join(f"{n} {k}" for k, n in sorted(report.by_status.items()))
    console.print(f"sweep {report.name}: {report.runs} runs ({counts})")
    lo, hi = report.interval_95
    need = "" if report.require_pass_rate is None or report.arms else f"; required {report.require_pass_rate:.1%}"
    pooled = " (all arms pooled; per arm below)" if report.arms else ""
    console.print(f"pass rate {report.pass_rate:.1%} ({report.passed}/{report.runs}){pooled}, "
                  f"Wilson 95% CI {lo:.1%} - {hi:.1%}{need}")
    if report.stopped.get("early"):
        console.print(f"stopped early after {report.stopped.get('points_judged')} of {report.stopped.get('points')} "
                      f"{'points' if report.arms else 'runs'}: {report.stopped.get('why')}")
    if report.arms:
        _print_arms(report, console)
    crit = list(report.groups[0].criteria) if report.groups else []
    rob = Table(title="robustness (probability, Wilson 95% CI)", title_justify="left", box=None, pad_edge=False)
    for col in ("group", "n", "pass", "diverged", *crit):
        rob.add_column(col, justify="left" if col == "group" else "right")
    for g in report.groups:
        label = ", ".join(f"{k}={_fmt(v)}" for k, v in g.group.items()) or "all runs"
        rob.add_row(label, str(g.n), _prob(g.passed), _prob(g.diverged), *(_prob(g.criteria[c]) for c in crit))
    console.print(rob)
    table = Table(title="metrics", title_justify="left", box=None, pad_edge=False)
    for col in ("metric", "unit", "n", "null", "min", "p5", "median", "p95", "max"):
        table.add_column(col, justify="left" if col in ("metric", "unit") else "right")
    for m in report.metrics:  # the unit from summary.parquet's field metadata (the metric registry)
        table.add_row(m.name, unit_text(m.unit), str(m.count), str(m.missing),
                      *(_num(v) for v in (m.min, m.p5, m.median, m.p95, m.max)))
    console.print(table)
    if report.worst:
        wt = Table(title=f"worst {len(report.worst)} runs", title_justify="left", box=None, pad_edge=False)
        arm = ["arm"] if report.arms else []
        for col in ("run_id", "index", *arm, "status", "pass", *report.parameters, "reason"):
            wt.add_column(col)
        for r in report.worst:
            wt.add_row(r["run_id"], str(r["index"]), *([str(r.get("arm"))] if arm else []), r["status"],
                       "yes" if r["pass"] else "no", *(_fmt(r.get(p)) for p in report.parameters),
                       r.get("reason") or "")
        console.print(wt)


def _print_arms(report, console) -> None:
    """Per-arm pass rates and failure probabilities, the paired tables and the gates."""
    from rich.table import Table

    from hsavctl.sweep.arms import gate_text

    crit = list(report.arms[0].violated)
    need = {g.arm: g for g in report.gates if g.kind == "pass_rate"}
    table = Table(title="per arm (probability, Wilson 95% CI)", title_justify="left", box=None, pad_edge=False)
    for col in ("arm", "runs", "pass", "required", "diverged", *(f"{c} violated" for c in crit), "any violated"):
        table.add_column(col, justify="left" if col == "arm" else "right")
    for r in report.arms:
        g = need.get(r.arm)
        table.add_row(r.arm, str(r.runs), _prob(r.passed), "-" if g is None else f"{g.required:.1%}",
                      _prob(r.diverged), *(_prob(r.violated[c]) for c in crit), _prob(r.any_violated))
    console.print(table)
    if report.comparisons:
        pt = Table(title="paired on common vehicles (difference of pass rates: Newcombe 1998 method 10; "
                   "p: McNemar exact)", title_justify="left", box=None, pad_edge=False)
        for col in ("A", "B", "pairs", "both pass", "only A", "only B", "neither", "A - B", "95% CI", "p (two-sided)",
                    "p (A no better)"):
            pt.add_column(col, justify="left" if col in ("A", "B") else "right")
        for c in report.comparisons:
            lo, hi = c.difference_interval
            pt.add_row(c.a, c.b, str(c.n), str(c.both), str(c.only_a), str(c.only_b), str(c.neither),
                       f"{c.difference:+.1%}", f"{lo:+.1%} to {hi:+.1%}", f"{c.p_value:.3g}",
                       f"{c.p_value_a_better:.3g}")
        console.print(pt)
        mt = Table(title="median paired difference A - B per metric (95% order-statistic CI)", title_justify="left",
                   box=None, pad_edge=False)
        metrics = list(report.comparisons[0].metrics)
        for col in ("A", "B", *metrics):
            mt.add_column(col, justify="left" if col in ("A", "B") else "right")
        for c in report.comparisons:
            mt.add_row(c.a, c.b, *(_median(c.metrics[m]) for m in metrics))
        console.print(mt)
    for g in report.gates:
        if g.kind == "paired":
            console.print(f"gate {'met' if g.met else 'NOT met'}: {gate_text(g)}")


def _median(d) -> str:
    lo, hi = d.interval_95
    return f"{_num(d.median)} [{_num(lo)}, {_num(hi)}] (n={d.pairs})"


def _prob(p) -> str:
    lo, hi = p.interval_95
    return f"{p.value:.1%} [{lo:.1%}, {hi:.1%}]"


def register(app: typer.Typer) -> None:
    app.command("sweep")(sweep)
    app.command("summarize")(summarize)
    try:  # plug the sweep file kind into `hsavctl validate` and `hsavctl schema --kind sweep`
        from hsavctl.cli import validate
    except ImportError:  # pragma: no cover - validate is part of the package
        return
    validate.KIND_VALIDATORS.setdefault("sweep", _validate_sweep)
    validate.SCHEMA_MODELS.setdefault("sweep", "hsavctl.sweep.schema:Sweep")
