"""A finished sweep as a value: :class:`SweepResults` (what :func:`hsavctl.open_sweep` and
:func:`hsavctl.run_sweep` return), read through :mod:`hsavctl.sweep.folder`."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hsavctl.sweep import folder as SF
from hsavctl.sweep.folder import PassRate

if TYPE_CHECKING:
    import pyarrow

    from hsavctl.results import Run

__all__ = ["SweepResults", "PassRate"]


@dataclass(frozen=True)
class SweepResults:
    """A finished sweep's folder: summary.parquet as a pyarrow Table, manifest.json, and its runs."""

    path: Path
    """The sweep's folder, ``DIR/<sweep>/``."""
    summary: pyarrow.Table
    """One row per run: run_id, index, sample, seed, status, reason, the swept parameters (dotted
    paths), every metric, ``pass_<metric>`` per criterion and ``pass``."""
    manifest: dict[str, Any]
    """manifest.json: sweep file text, seed, counts, versions, timings."""

    @classmethod
    def open(cls, sweep_dir: Path | str) -> SweepResults:
        """Read a finished sweep folder; raises RunFolderError when it is not one."""
        sweep_dir = Path(sweep_dir)
        return cls(sweep_dir, SF.read_summary_table(sweep_dir), SF.read_manifest(sweep_dir))

    @property
    def name(self) -> str:
        return str(self.manifest.get("name") or self.path.name)

    @property
    def criteria(self) -> dict[str, dict[str, float | None]]:
        """metric -> {"min", "max"} bounds a passing run meets."""
        return SF.criteria_bounds(self.summary, self.manifest)

    def rows(self) -> list[dict[str, Any]]:
        """summary.parquet as one dict per run."""
        return self.summary.to_pylist()

    def pass_rate(self, arm: str | None = None) -> PassRate:
        """The fraction of runs (of arm ``arm``; None: all) that pass (status ok and every criterion
        met), with its Wilson 95 % interval: ``.rate``, ``.passed``, ``.runs``, ``.interval_95``."""
        rows = self.rows()
        if arm is not None:
            self._known_arm(arm)
            rows = [r for r in rows if r.get("arm") == arm]
        return SF.pass_rate(rows, self.criteria)

    @property
    def arms(self) -> list[str]:
        """The arms in file order; ``[]`` for a sweep without arms."""
        if "arm" not in self.summary.column_names:
            return []
        declared = [str(a) for a in (self.manifest.get("arms") or {})]
        seen = [a for a in dict.fromkeys(self.summary.column("arm").to_pylist()) if a is not None]
        return declared + [a for a in seen if a not in declared]

    def _known_arm(self, arm: str) -> None:
        if arm not in self.arms:
            from hsavctl.errors import InputError

            known = ", ".join(self.arms) or "none: the sweep has no arms"
            raise InputError(f"{self.path}: no arm {arm!r}; the arms are {known}")

    def _passes(self):
        criteria = self.criteria
        return lambda r: SF.row_passes(r, criteria)

    def per_arm(self) -> list:
        """One :class:`~hsavctl.sweep.arms.ArmResult` per arm (one for all runs without arms): pass
        rate, P(diverged), P(each criterion violated), P(any violated), with Wilson 95 % intervals."""
        from hsavctl.sweep.arms import arm_results

        return arm_results(self.rows(), list(self.criteria), self.arms, passed=self._passes())

    def compare(self, a: str, b: str):
        """Arm ``a`` against arm ``b`` on their common vehicles: a
        :class:`~hsavctl.sweep.paired.Comparison` with ``both``, ``only_a``, ``only_b``, ``neither``,
        ``p_value`` (McNemar exact, two-sided), ``p_value_a_better`` (one-sided), ``difference`` (of
        the pass rates) and ``difference_interval`` (Newcombe 1998 method 10, 95 %), and ``metrics``:
        the median paired difference of each criterion's metric with its 95 % interval."""
        from hsavctl.sweep.paired import compare_rows

        self._known_arm(a)
        self._known_arm(b)
        return compare_rows(self.rows(), a, b, passed=self._passes(), metrics=list(self.criteria))

    def pairs(self) -> list[tuple[str, str]]:
        """The pairs the sweep file names (``pairs:``), else every pair of arms in file order."""
        spec = self._spec()
        named = spec.get("pairs")
        if isinstance(named, list) and all(isinstance(p, list) and len(p) == 2 for p in named):
            return [(str(a), str(b)) for a, b in named]
        arms = self.arms
        return [(a, b) for i, a in enumerate(arms) for b in arms[i + 1:]]

    def comparisons(self) -> list:
        """:meth:`compare` for every pair of :meth:`pairs`."""
        return [self.compare(a, b) for a, b in self.pairs()]

    def gates(self) -> list:
        """The sweep's gates (:mod:`hsavctl.sweep.arms`) judged on its rows; ``exit_code`` of
        :mod:`hsavctl.sweep.arms` turns them into ``hsavctl sweep``'s exit code."""
        from hsavctl.sweep.arms import gate_spec_of, gates

        return gates(gate_spec_of(self._spec()), self.per_arm(), self.rows(), passed=self._passes())

    def _spec(self) -> dict[str, Any]:
        import yaml

        try:
            spec = yaml.safe_load(self.manifest.get("sweep_yaml") or "") or {}
        except yaml.YAMLError:
            return {}
        return spec if isinstance(spec, dict) else {}

    def run(self, run_id: str) -> Run:
        """One run, opened (see :func:`hsavctl.open_run`)."""
        from hsavctl.runner import open_run

        return open_run(SF.run_dir(self.path, run_id))

    def runs(self) -> Iterator[Run]:
        """Every run in table order, opened one at a time (a Run holds its whole time series)."""
        for row in self.rows():
            yield self.run(row["run_id"])

    def worst(self, n: int = 5) -> list[dict[str, Any]]:
        """The ``n`` worst rows: failed, diverged, failing the criteria, then closest to a bound
        (the ranking ``hsavctl summarize`` and ``hsavctl report`` print)."""
        criteria = self.criteria
        return [dict(r) for r in SF.worst_runs(self.rows(), criteria, n, passed=lambda r: SF.row_passes(r, criteria))]

    def __repr__(self) -> str:
        return (f"SweepResults({self.name!r}, {self.summary.num_rows} runs, pass rate {self.pass_rate()}, "
                f"path={str(self.path)!r})")
