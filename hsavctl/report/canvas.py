"""matplotlib for the report figures: imported inside :func:`matplotlib_api` (the ``report``
extra), figures drawn on ``Figure`` objects with the Agg canvas (no pyplot, no global backend
switch), in a style readable at print size, written atomically."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from hsavctl.errors import InputError
from hsavctl.io.atomic import atomic_path

__all__ = ["PAPER_RC", "INSTALL_HINT", "MAX_POINTS", "matplotlib_api", "paper_style", "new_figure", "save_figure",
           "decimate"]

INSTALL_HINT = "install the report extra: pip install -e '.[report]'"
MAX_POINTS = 20000  # samples drawn per line; longer series are decimated by a stride
# Readable at print size: a paper figure, not a screen dashboard.
PAPER_RC: dict[str, Any] = {
    "font.size": 10,
    "axes.titlesize": 10.5,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": 8.5,
    "legend.framealpha": 0.85,
    "figure.titlesize": 13,
    "axes.grid": True,
    "grid.alpha": 0.4,
    "grid.linestyle": ":",
    "lines.linewidth": 1.5,
    "axes.formatter.useoffset": False,  # 110000 ft, not "1e5 + ..."
    "axes.formatter.limits": (-4, 6),
    "mathtext.fontset": "dejavusans",
    "savefig.dpi": 150,
}



def matplotlib_api():
    """``(Figure, FigureCanvasAgg, Line2D, rc_context)`` from matplotlib.

    Raises:
        InputError: matplotlib is not installed (the ``report`` extra).
    """
    try:
        from matplotlib import rc_context
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
    except ImportError:
        raise InputError(INSTALL_HINT) from None
    return Figure, FigureCanvasAgg, Line2D, rc_context


def paper_style():
    """A context manager applying :data:`PAPER_RC` (figures must be created inside it)."""
    return matplotlib_api()[3](PAPER_RC)


def new_figure(nrows: int, ncols: int, *, width_in: float, height_in: float):
    """A constrained-layout Figure on an Agg canvas and its axes array (``nrows x ncols``)."""
    Figure, FigureCanvasAgg, _, _ = matplotlib_api()
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False)
    return fig, axes


def save_figure(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` as PNG, atomically; return ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path


def decimate(*arrays: np.ndarray, max_points: int = MAX_POINTS) -> list[np.ndarray]:
    """The arrays subsampled by a common stride to at most ``max_points`` samples (the last kept)."""
    n = len(arrays[0])
    if n <= max_points:
        return list(arrays)
    idx = np.unique(np.append(np.arange(0, n, math.ceil(n / max_points)), n - 1))
    return [a[idx] for a in arrays]
