"""Figures and Markdown reports of runs and sweeps (the optional ``report`` extra: matplotlib).

* :mod:`hsavctl.report.figures`: reading a run directory and drawing the paper's layout
  (figure-response.png, figure-internals.png).
* :mod:`hsavctl.report.sweep_report`: a sweep's envelope, histograms and report.md.
* :mod:`hsavctl.report.compare`: several runs overlaid in one figure, with a metrics table.

matplotlib is imported only inside the functions that draw, so importing this package is cheap
and works without the extra; drawing without it raises :class:`~hsavctl.errors.InputError`.
"""
