"""A finished sweep in the forms CI systems read: a JUnit XML file and a Markdown summary.

* :func:`junit_xml`: one ``<testcase>`` per run (vehicle). Each violated criterion is a
  ``<failure type="criterion">`` giving the metric's value and its bound; a diverged run is a
  ``<failure type="diverged">`` with its reason (and its violated criteria); a run that failed
  (an exception, a dead worker, no trim) is an ``<error type="failed">`` with its reason. One
  ``<testsuite>`` per arm (one for a sweep without arms), and one ``<sweep>.gates`` suite with a
  test case per gate (``require_pass_rate`` per arm, the paired gate).
* :func:`summary_markdown`: pass rates with their Wilson 95 % intervals per arm, the gates, the
  criteria's violation counts and the worst runs, for a CI step summary (``$GITHUB_STEP_SUMMARY``).

Both are built from the sweep folder (:class:`~hsavctl.sweep.results.SweepResults`), so they can
be written for any finished sweep, and both hold the same numbers as ``hsavctl summarize``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hsavctl.errors import InputError, OutputError
from hsavctl.io.atomic import write_text_atomic

__all__ = ["violations", "junit_xml", "summary_markdown", "check_output_file", "write_ci_files"]


def _num(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "null"
    return f"{float(value):.6g}"


def _with_unit(value: Any, unit: str | None) -> str:
    text = _num(value)
    return f"{text} {unit}" if unit and unit != "-" and text != "null" else text


def violations(row: Mapping[str, Any], criteria: Mapping[str, Mapping[str, float | None]],
               units: Mapping[str, str | None] | None = None) -> list[tuple[str, str]]:
    """``(metric, message)`` per criterion the run violates (``pass_<metric>`` false), e.g.
    ``altitude_final_error_ft = 23.4 ft, above its max 20 ft``; a null metric is named as such."""
    units = units or {}
    out = []
    for name, bounds in criteria.items():
        if row.get(f"pass_{name}") is not False:
            continue
        value, unit = row.get(name), units.get(name)
        lo, hi = bounds.get("min"), bounds.get("max")
        if value is None or (isinstance(value, float) and not math.isfinite(value)):
            need = " and ".join(t for t in ((f"min {_with_unit(lo, unit)}" if lo is not None else ""),
                                            (f"max {_with_unit(hi, unit)}" if hi is not None else "")) if t)
            out.append((name, f"{name} = null (undefined for this run), bounds {need or 'not recorded'}"))
        elif hi is not None and value > hi:
            out.append((name, f"{name} = {_with_unit(value, unit)}, above its max {_with_unit(hi, unit)}"))
        elif lo is not None and value < lo:
            out.append((name, f"{name} = {_with_unit(value, unit)}, below its min {_with_unit(lo, unit)}"))
        else:
            out.append((name, f"{name} = {_with_unit(value, unit)}, outside its bounds"))
    return out


def _parameters_text(row: Mapping[str, Any], parameters: Sequence[str]) -> str:
    parts = []
    for p in parameters:
        v = row.get(p)
        parts.append(f"{p}={_num(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v}")
    return ", ".join(parts)


def _case_name(row: Mapping[str, Any], parameters: Sequence[str]) -> str:
    params = _parameters_text(row, parameters)
    return f"run {row.get('index')} {row.get('run_id')}" + (f" ({params})" if params else "")


def _units(results, names: Sequence[str]) -> dict[str, str | None]:
    from hsavctl.sweep.summary import metric_of

    return {n: getattr(metric_of(results.summary, n), "unit", None) for n in names}


def junit_xml(results) -> str:
    """The JUnit XML text of a finished sweep (:class:`~hsavctl.sweep.results.SweepResults`)."""
    rows = results.rows()
    criteria = results.criteria
    parameters = [p for p in results.manifest.get("parameters") or [] if p in results.summary.column_names]
    units = _units(results, list(criteria))
    passes = _passes(criteria)
    name = results.name
    root = ET.Element("testsuites", name=name)
    totals = {"tests": 0, "failures": 0, "errors": 0, "time": 0.0}
    for arm_result in results.per_arm():
        arm = arm_result.arm
        members = [r for r in rows if arm is None or r.get("arm") == arm]
        suite_name = name if arm is None else f"{name}.{arm}"
        suite = ET.SubElement(root, "testsuite", name=suite_name)
        props = ET.SubElement(suite, "properties")
        lo, hi = arm_result.passed.interval_95
        for key, value in (("runs", arm_result.runs), ("passed", arm_result.passed.successes),
                           ("pass_rate", _num(arm_result.passed.value if arm_result.runs else None)),
                           ("pass_rate_wilson_95", f"{lo:.6g} {hi:.6g}"),
                           ("require_pass_rate", _num(_required(results, arm)))):
            ET.SubElement(props, "property", name=key, value=str(value))
        failures = errors = 0
        elapsed = 0.0
        for r in members:
            seconds = r.get("wall_time_s")
            seconds = float(seconds) if isinstance(seconds, (int, float)) and math.isfinite(seconds) else 0.0
            elapsed += seconds
            case = ET.SubElement(suite, "testcase", classname=suite_name, name=_case_name(r, parameters),
                                 time=f"{seconds:.3f}")
            status, reason = r.get("status"), r.get("reason") or ""
            if status == "failed":
                errors += 1
                ET.SubElement(case, "error", type="failed", message=f"failed: {reason or 'no reason recorded'}")
            elif not passes(r):
                failures += 1
                if status == "diverged":
                    ET.SubElement(case, "failure", type="diverged", message=f"diverged: {reason}")
                for _, message in violations(r, criteria, units):
                    ET.SubElement(case, "failure", type="criterion", message=message)
            out = ET.SubElement(case, "system-out")
            out.text = (f"run_id {r.get('run_id')}; folder runs/{r.get('run_id')}; status {status}"
                        + (f" ({reason})" if reason else "")
                        + (f"; {_parameters_text(r, parameters)}" if parameters else ""))
        suite.set("tests", str(len(members)))
        suite.set("failures", str(failures))
        suite.set("errors", str(errors))
        suite.set("skipped", "0")
        suite.set("time", f"{elapsed:.3f}")
        for key, value in (("tests", len(members)), ("failures", failures), ("errors", errors), ("time", elapsed)):
            totals[key] += value
    gates = results.gates()
    if gates:
        from hsavctl.sweep.arms import gate_text

        suite = ET.SubElement(root, "testsuite", name=f"{name}.gates", tests=str(len(gates)),
                              failures=str(sum(1 for g in gates if not g.met)), errors="0", skipped="0", time="0")
        for g in gates:
            label = (f"{g.arm} better than {g.than}" if g.kind == "paired"
                     else f"pass rate{' of ' + g.arm if g.arm is not None else ''} >= {g.required:g}")
            case = ET.SubElement(suite, "testcase", classname=f"{name}.gates", name=label, time="0")
            if not g.met:
                ET.SubElement(case, "failure", type=g.kind, message=gate_text(g))
        totals["tests"] += len(gates)
        totals["failures"] += sum(1 for g in gates if not g.met)
    root.set("tests", str(totals["tests"]))
    root.set("failures", str(totals["failures"]))
    root.set("errors", str(totals["errors"]))
    root.set("time", f"{totals['time']:.3f}")
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _passes(criteria):
    from hsavctl.sweep.folder import row_passes

    return lambda r: row_passes(r, criteria)


def _required(results, arm: str | None) -> float | None:
    for g in results.gates():
        if g.kind == "pass_rate" and g.arm == arm:
            return g.required
    return None


def _pct(x: float | None) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1%}"


def summary_markdown(results, *, worst: int = 10) -> str:
    """The Markdown summary of a finished sweep: pass rates per arm with their Wilson 95 %
    intervals and gates, the criteria's violation counts, and the ``worst`` worst runs."""
    from hsavctl.report.sweep_data import fmt, markdown_table
    from hsavctl.sweep.arms import exit_code, gate_text

    m = results.manifest
    gates = results.gates()
    code = exit_code(gates)
    counts = m.get("counts") or {}
    criteria = results.criteria
    units = _units(results, list(criteria))
    lines = [f"## Sweep `{results.name}`: {'passed' if code == 0 else 'FAILED'}", ""]
    reused = f" ({counts['reused']} reused from an earlier attempt)" if counts.get("reused") else ""
    lines.append(f"{counts.get('runs', results.summary.num_rows)} runs: {counts.get('ok', 0)} ok, "
                 f"{counts.get('diverged', 0)} diverged, {counts.get('failed', 0)} failed{reused}. A run passes "
                 "when its status is ok and it meets every criterion; intervals are Wilson 95 %.")
    stopped = m.get("stopped")
    if isinstance(stopped, Mapping) and stopped.get("early"):
        lines.append(f"\nStopped early after {stopped.get('points_judged')} of {stopped.get('points')} "
                     f"{'points' if results.arms else 'runs'}: {stopped.get('why')} ({stopped.get('method')}, "
                     f"{stopped.get('confidence', 0.95):.0%}, valid at every look).")
    lines.append("")
    need = {g.arm: g for g in gates if g.kind == "pass_rate"}
    table = []
    for r in results.per_arm():
        lo, hi = r.passed.interval_95
        g = need.get(r.arm)
        table.append([r.arm or results.name, str(r.runs), str(r.passed.successes),
                      _pct(r.passed.value if r.runs else None), f"{_pct(lo)} - {_pct(hi)}",
                      _pct(g.required) if g else "-",
                      "-" if g is None else ("met" if g.met else "**NOT met**")])
    lines += [markdown_table(["arm" if results.arms else "sweep", "runs", "passed", "pass rate", "95 % interval",
                              "required", "gate"], table), ""]
    for g in gates:
        if g.kind == "paired":
            lines += [f"* paired gate {'met' if g.met else '**NOT met**'}: {gate_text(g)}", ""]
    if criteria:
        rows = []
        for r in results.per_arm():
            for c, p in r.violated.items():
                lo, hi = p.interval_95
                rows.append(([r.arm] if results.arms else []) + [
                    f"`{c}`", _bounds_text(criteria[c], units.get(c)), f"{p.successes} / {p.n}",
                    f"{_pct(lo)} - {_pct(hi)}"])
        arm_col = ["l"] if results.arms else []
        lines += ["### Criteria", "", markdown_table((["arm"] if results.arms else []) + [
            "criterion", "bound", "violated", "95 % interval"], rows, [*arm_col, "l", "l", "r", "r"]), ""]
    passes = _passes(criteria)
    failing = sum(1 for r in results.rows() if not passes(r))
    bad = [r for r in results.worst(worst) if not passes(r)]
    if bad:
        parameters = [p for p in m.get("parameters") or [] if p in results.summary.column_names]
        header = ["run", *(["arm"] if results.arms else []), "status", *parameters, "violated"]
        rows = []
        for r in bad:
            why = [f"{r.get('status')}: {r.get('reason')}"] if r.get("status") != "ok" and r.get("reason") else []
            what = "; ".join(why + [msg for _, msg in violations(r, criteria, units)])
            rows.append([f"`{r.get('run_id')}`", *([str(r.get("arm"))] if results.arms else []), str(r.get("status")),
                         *[fmt(r.get(p)) for p in parameters], what])
        lines += [f"### Worst runs ({len(bad)} of {failing} failing)",
                  "", markdown_table(header, rows, ["l"] * (len(header) - len(parameters) - 1)
                                     + ["r"] * len(parameters) + ["l"]), ""]
    else:
        lines += ["Every run passed.", ""]
    return "\n".join(lines)


def _bounds_text(bounds: Mapping[str, float | None], unit: str | None) -> str:
    parts = []
    if bounds.get("min") is not None:
        parts.append(f">= {_with_unit(bounds['min'], unit)}")
    if bounds.get("max") is not None:
        parts.append(f"<= {_with_unit(bounds['max'], unit)}")
    return " and ".join(parts) or "-"


def check_output_file(path: Path | None, option: str) -> None:
    """Refuse (InputError, before anything runs) an output file that cannot be written: a folder,
    or a file in a folder that does not exist."""
    if path is None:
        return
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder, not a file")
    if not path.parent.is_dir():
        raise InputError(f"{option} {path}: the folder {path.parent} does not exist")


def write_ci_files(results, *, junit: Path | None = None, summary_md: Path | None = None) -> None:
    """Write the JUnit XML and the Markdown summary of a finished sweep (each atomically).

    Raises:
        OutputError: a file cannot be written (a full disk, no permission).
    """
    for path, text in ((junit, junit_xml), (summary_md, summary_markdown)):
        if path is None:
            continue
        try:
            write_text_atomic(Path(path), text(results))
        except OSError as exc:
            raise OutputError(f"{path}: cannot write it: {exc.strerror or exc}") from None
