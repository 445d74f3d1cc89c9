"""The search against its uniform baseline over several seeds: one falsify file run once per seed
(``optimizer.seed`` and the baseline's seed both set to it), then a Markdown table of the runs each
method needed to its first failure and the smallest margin each reached within the budget.

    python benchmarks/falsify_seeds.py scenarios/falsify/paper-gains-corner.yaml --seeds 1 2 3 4 5 \
        --out results/falsify-seeds --workers 2

Each seed's falsify folder is ``OUT/<name>-seed<S>/`` (``--resume`` continues killed ones).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import yaml


def _seed_file(path: Path, seed: int, folder: Path) -> Path:
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data["name"] = f"{data['name']}-seed{seed}"
    data["base"] = str((path.parent / data["base"]).resolve())
    data["optimizer"]["seed"] = seed
    data["baseline"] = {**(data.get("baseline") or {}), "enabled": True, "seed": seed}
    out = folder / f"{data['name']}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return out


def _cell(value) -> str:
    return "none" if value is None else f"{value}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("falsify_file", type=Path)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--out", type=Path, default=Path("results/falsify-seeds"))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--resume", action="store_true")
    args = ap.parse_args(argv)

    import hsavctl

    args.out.mkdir(parents=True, exist_ok=True)
    files = args.out / "files"
    files.mkdir(exist_ok=True)
    rows = []
    for seed in args.seeds:
        outcome = hsavctl.falsify(_seed_file(args.falsify_file, seed, files), out=args.out, workers=args.workers,
                                  resume=args.resume)
        s = outcome.summary
        rows.append((seed, s["search"], s["baseline"]))
        print(f"seed {seed}: search first failure {_cell(s['search']['first_failure_run'])}, smallest margin "
              f"{s['search']['smallest_margin']:.4g}; baseline {_cell(s['baseline']['first_failure_run'])}, "
              f"{s['baseline']['smallest_margin']:.4g}", file=sys.stderr, flush=True)
    budget = rows[0][1]["runs"]
    print(f"{args.falsify_file} (budget {budget} runs per method)\n")
    print("| seed | search: runs to first failure | search: smallest margin | baseline: runs to first failure "
          "| baseline: smallest margin |")
    print("|---:|---:|---:|---:|---:|")
    for seed, s, b in rows:
        print(f"| {seed} | {_cell(s['first_failure_run'])} | {s['smallest_margin']:.4f} | "
              f"{_cell(b['first_failure_run'])} | {b['smallest_margin']:.4f} |")
    for name, k in (("search", 1), ("baseline", 2)):
        found = [r[k]["first_failure_run"] for r in rows if r[k]["first_failure_run"] is not None]
        print(f"\n{name}: a failure found with {len(found)} of {len(rows)} seeds"
              + (f", median runs to it {statistics.median(found)}" if found else "")
              + f"; median smallest margin {statistics.median(r[k]['smallest_margin'] for r in rows):.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
