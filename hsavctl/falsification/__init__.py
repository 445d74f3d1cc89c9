"""Falsification: the vehicles of an uncertainty box a design fails on, searched by restarted CMA-ES
and compared with uniform random sampling (docs/falsification.md).

* :mod:`~hsavctl.falsification.schema` -- the falsify file's pydantic models;
* :mod:`~hsavctl.falsification.plan` -- loading and checking a falsify file, the normalised box;
* :mod:`~hsavctl.falsification.margin` -- the robustness margin of one run;
* :mod:`~hsavctl.falsification.batch` -- one batch of vehicles as one sweep folder, graded;
* :mod:`~hsavctl.falsification.search` -- CMA-ES with IPOP/BIPOP restarts, the baseline, history.parquet
  and its replay on resume;
* :mod:`~hsavctl.falsification.run` -- :func:`falsify`, the falsify folder, worst.yaml and falsify.json;
* :mod:`~hsavctl.falsification.report` -- the figures.

Importing this package is cheap; numpy, pycma and the executors are imported when a search runs.
"""

from __future__ import annotations

__all__ = ["falsify"]


def falsify(path, *, out="results", executor="local", workers=None, scheduler=None, resume=False,
            on_batch=None, on_progress=None):
    """Search the box of the falsify file ``path`` into ``out/<name>/``; see
    :func:`hsavctl.falsification.run.falsify`."""
    from hsavctl.falsification.run import falsify as _falsify

    return _falsify(path, out=out, executor=executor, workers=workers, scheduler=scheduler, resume=resume,
                    on_batch=on_batch, on_progress=on_progress)
