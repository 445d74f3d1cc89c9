"""Sweeps: many runs of one base scenario with some keys varied, judged by criteria.

* :mod:`~hsavctl.sweep.schema` -- the sweep file's pydantic models;
* :mod:`~hsavctl.sweep.expand` -- loading, validating and expanding a sweep file into runs;
* :mod:`~hsavctl.sweep.checks` -- checking a sweep file's entries against its base scenario;
* :mod:`~hsavctl.sweep.draws` -- the pure expansion: grid points, seeded draws, one arm's points;
* :mod:`~hsavctl.sweep.executors` -- running them: local processes or dask;
* :mod:`~hsavctl.sweep.loop` -- the sweep loop: resume, execution, summary.parquet and manifest.json;
* :mod:`~hsavctl.sweep.early_stop` -- the loop's early stop (``stop_when``) bookkeeping;
* :mod:`~hsavctl.sweep.manifest` -- the per-arm judgement and what manifest.json holds;
* :mod:`~hsavctl.sweep.bookkeeping` -- the output folder's lock, timestamps and versions (shared
  by sweep, tune and falsify);
* :mod:`~hsavctl.sweep.folder` -- the sweep folder: its file names, summary.parquet, manifest.json,
  the pass rule and the pass rate;
* :mod:`~hsavctl.sweep.summary` -- the numbers ``hsavctl summarize`` prints;
* :mod:`~hsavctl.sweep.results` -- :class:`SweepResults`, a finished sweep as a value;
* :mod:`~hsavctl.sweep.stats` -- Wilson and Clopper-Pearson intervals of the pass rate.

See docs/sweeps.md. Importing this package is cheap; the modules import numpy, scipy or dask only
when they need them.
"""
