"""``simulation.accuracy: batch`` against ``reference`` on a sweep's vehicles: every run's pass/fail
decision, and the largest differences of the criteria's and the headline metrics.

    python benchmarks/batch_validation.py                                   # the 200 robustness vehicles
    python benchmarks/batch_validation.py scenarios/sweeps/robustness-dsc-nn-vs-nominal.yaml
    python benchmarks/batch_validation.py --samples 20 --workers 2

Runs the real ``hsavctl sweep`` twice into a temporary folder (``outputs.timeseries: none``), the
second time with ``simulation.accuracy=batch`` added to the sweep's overrides, pairs the runs by
their sample (and arm) and prints: the number of runs whose decision differs (the goal is 0), the
largest absolute difference of each metric, the steps and right-hand-side evaluations per run, and
the wall time of each sweep. Exits 1 when a decision differs.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq
import yaml

REPO = Path(__file__).resolve().parent.parent
DEFAULT = REPO / "scenarios" / "sweeps" / "robustness-fig1-tuned.yaml"
KEY_COLUMNS = ("index", "arm")  # what pairs a run with its twin: the expansion order is the same


def sweep_file(study: Path, folder: Path, accuracy: str, samples: int | None) -> Path:
    spec = yaml.safe_load(study.read_text())
    spec["base"] = str((study.parent / spec["base"]).resolve())
    spec["name"] = f"{spec['name']}-{accuracy}"
    spec["overrides"] = list(spec.get("overrides") or []) + [f"simulation.accuracy={accuracy}"]
    spec["outputs"] = {**(spec.get("outputs") or {}), "timeseries": "none"}
    if samples is not None:
        spec["samples"] = samples
    path = folder / f"{accuracy}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def run(path: Path, out: Path, workers: int) -> tuple[list[dict], float]:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "hsavctl", "sweep", str(path), "--out", str(out), "--workers",
                           str(workers), "--quiet"], capture_output=True, text=True)
    wall_s = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        sys.exit(f"hsavctl sweep failed ({proc.returncode}):\n{proc.stderr}")
    name = yaml.safe_load(path.read_text())["name"]
    integ = [json.loads(f.read_text()).get("integrator") or {} for f in (out / name / "runs").glob("*/summary.json")]
    return pq.read_table(out / name / "summary.parquet").to_pylist(), integ, wall_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", nargs="?", type=Path, default=DEFAULT, help="sweep YAML (default: robustness-fig1-tuned)")
    ap.add_argument("--samples", type=int, default=None, help="override the sweep's samples")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    spec = yaml.safe_load(args.study.read_text())
    criteria = list((spec.get("criteria") or {}).keys())
    from hsavctl.sim.metrics import headline_metrics

    metrics = list(dict.fromkeys(criteria + headline_metrics()))
    with tempfile.TemporaryDirectory(prefix="hsavctl-batch-") as tmp:
        folder = Path(tmp)
        tables, integ, walls = {}, {}, {}
        for accuracy in ("reference", "batch"):
            tables[accuracy], integ[accuracy], walls[accuracy] = run(sweep_file(args.study, folder, accuracy, args.samples),
                                                    folder / "out", args.workers)
    keys = [k for k in KEY_COLUMNS if k in tables["reference"][0]]

    def by_key(rows):
        return {tuple(r[k] for k in keys): r for r in rows}

    ref, bat = by_key(tables["reference"]), by_key(tables["batch"])
    if ref.keys() != bat.keys():
        sys.exit(f"the two sweeps have different runs: {len(ref)} and {len(bat)}")
    differ = [k for k in ref if bool(ref[k]["pass"]) != bool(bat[k]["pass"])]
    status = [k for k in ref if ref[k]["status"] != bat[k]["status"]]
    print(f"{args.study.name}: {len(ref)} runs, {sum(bool(r['pass']) for r in ref.values())} pass (reference), "
          f"pass/fail decisions that differ under batch: {len(differ)}, statuses that differ: {len(status)}")
    for k in sorted(set(differ) | set(status)):
        print(f"  {dict(zip(keys, k))}: reference {ref[k]['status']}, pass {ref[k]['pass']}; batch {bat[k]['status']}, "
              f"pass {bat[k]['pass']} ({bat[k].get('reason') or ''})")
    groups = {"runs passing in reference": [k for k in ref if ref[k]["pass"]],
              "all runs of the same status": [k for k in ref if k not in status]}
    print(f"{'max |batch - reference|':<34} " + " ".join(f"{g:>28}" for g in groups))
    for m in metrics:
        cells = []
        for members in groups.values():
            d = [abs(bat[k][m] - ref[k][m]) for k in members if ref[k].get(m) is not None and bat[k].get(m) is not None]
            cells.append(f"{max(d):>28.3e}" if d else f"{'-':>28}")
        print(f"{m:<34} " + " ".join(cells))
    for accuracy, table in integ.items():
        steps = sorted(r["steps"] for r in table if r.get("steps") is not None)
        nfev = sorted(r["rhs_evaluations"] for r in table if r.get("rhs_evaluations") is not None)
        med = (lambda v: v[len(v) // 2] if v else float("nan"))
        print(f"{accuracy:>9}: wall {walls[accuracy]:.1f} s with {args.workers} workers, median steps {med(steps)}, "
              f"median right-hand-side evaluations {med(nfev)}")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
