"""Tuning: controller gains searched by CMA-ES over populations of uncertain vehicles (docs/tuning.md).

* :mod:`~hsavctl.tuning.schema` -- the tune file's pydantic models;
* :mod:`~hsavctl.tuning.plan` -- loading and checking a tune file, the normalised coordinates;
* :mod:`~hsavctl.tuning.memory` -- the memory a tune needs, refused at load time when it cannot fit;
* :mod:`~hsavctl.tuning.generation` -- one generation as one sweep batch, and the cost;
* :mod:`~hsavctl.tuning.search` -- the CMA-ES ask/tell loop, its persisted state, history.parquet;
* :mod:`~hsavctl.tuning.finish` -- best.yaml and the validation sweeps;
* :mod:`~hsavctl.tuning.run` -- :func:`tune`, the tune folder and tune.json;
* :mod:`~hsavctl.tuning.report` -- the figures.

Importing this package is cheap; numpy, pycma and the executors are imported when a tune runs.
"""

from __future__ import annotations

__all__ = ["tune"]


def tune(path, *, out="results", executor="local", workers=None, scheduler=None, resume=False,
         on_generation=None, on_progress=None):
    """Tune the gains of the tune file ``path`` into ``out/<name>/``; see :func:`hsavctl.tuning.run.tune`."""
    from hsavctl.tuning.run import tune as _tune

    return _tune(path, out=out, executor=executor, workers=workers, scheduler=scheduler, resume=resume,
                 on_generation=on_generation, on_progress=on_progress)
