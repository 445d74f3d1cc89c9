"""Figures and Markdown reports of runs and sweeps (the optional ``report`` extra: matplotlib).

* :mod:`hsavctl.report.figures`: the paper's layout of a run (figure-response.png,
  figure-internals.png, figure-networks.png); :mod:`~hsavctl.report.networks` draws
  figure-networks.png, :mod:`~hsavctl.report.panels` holds the panels and the grid that draws them,
  :mod:`~hsavctl.report.run_data` reads a run directory, :mod:`~hsavctl.report.canvas` holds the
  matplotlib canvas and style.
* :mod:`hsavctl.report.sweep_report`: a sweep's report.md; :mod:`~hsavctl.report.sweep_data` reads
  the sweep and computes its numbers, :mod:`~hsavctl.report.sweep_figures` draws envelope.png and
  histograms.png.
* :mod:`hsavctl.report.compare`: several runs overlaid in one figure, with a metrics table.

matplotlib is imported only inside the functions that draw, so importing this package is cheap
and works without the extra; drawing without it raises :class:`~hsavctl.errors.InputError`.
"""
