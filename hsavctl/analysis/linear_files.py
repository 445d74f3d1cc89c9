"""A linear model's files: :func:`save_mat` (MATLAB), :func:`save_npz` (NumPy) and
:func:`check_out_target`, which lets them replace only a linear model's file that hsavctl wrote.
``LinearModel.save_mat`` and ``LinearModel.save_npz`` call these.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hsavctl.analysis.linear import LinearModel

__all__ = ["save_mat", "save_npz", "check_out_target"]


def save_mat(model: LinearModel, path: Path) -> None:
    """A MATLAB file (``scipy.io.savemat``, format 5), written atomically, for ``load``: the
    matrices ``A``, ``B``, ``C``, ``D``; the names ``state_names``, ``input_names``,
    ``output_names`` (cell arrays of char); ``trim`` (struct: alpha_rad, throttle, elevator_rad and
    the condition); ``operating_point`` (struct: altitude_ft, velocity_ft_s, flight_path_angle_rad,
    vehicle, uncertainty, velocity_loop) and ``eigenvalues`` (complex column). In MATLAB:
    ``m = load('cruise.mat'); sys = ss(m.A, m.B, m.C, m.D, 'StateName', m.state_names, ...)``."""
    from scipy.io import savemat

    from hsavctl import __version__
    from hsavctl.io.atomic import atomic_path

    def cell(names):
        out = np.empty((len(names), 1), dtype=object)
        out[:, 0] = list(names)
        return out

    path = Path(path)
    check_out_target(path)
    op = model.operating_point()
    op["uncertainty"] = {k: float(v) for k, v in op["uncertainty"].items()} or np.zeros((0, 0))
    op["velocity_loop"] = op["velocity_loop"] or np.zeros((0, 0))
    with atomic_path(Path(path)) as tmp, open(tmp, "wb") as fh:
        savemat(fh, {"A": model.A, "B": model.B, "C": model.C, "D": model.D, "state_names": cell(model.states),
                     "input_names": cell(model.inputs), "output_names": cell(model.outputs),
                     "trim": model.trim.as_dict(), "operating_point": op,
                     "eigenvalues": model.eigenvalues.reshape(-1, 1), "hsavctl_version": __version__},
                format="5", oned_as="column")


def save_npz(model: LinearModel, path: Path) -> None:
    """A, B, C, D, the names and the trim in one ``.npz``, written atomically; an existing
    ``path`` is replaced only when it is such a file (:func:`check_out_target`)."""
    import json

    from hsavctl import __version__
    from hsavctl.io.atomic import atomic_path

    path = Path(path)
    check_out_target(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, A=model.A, B=model.B, C=model.C, D=model.D, states=np.array(model.states),
                 inputs=np.array(model.inputs), outputs=np.array(model.outputs),
                 eigenvalues=model.eigenvalues, trim_json=np.array(json.dumps(model.trim.as_dict())),
                 vehicle=np.array(model.vehicle), hsavctl_version=np.array(__version__))


_NPZ_KEYS = frozenset({"A", "B", "C", "D", "states", "inputs", "outputs", "eigenvalues", "trim_json", "vehicle"})
_MAT_KEYS = frozenset({"A", "B", "C", "D", "state_names", "input_names", "output_names", "trim", "operating_point",
                       "eigenvalues"})
_OUT_MAX_BYTES = 1 << 20  # ours are a few kB


def _written_by_hsavctl(path: Path) -> bool:
    """Whether ``path`` holds exactly the variables of a linear model hsavctl wrote: an ``.npz`` read
    without unpickling anything, or a ``.mat`` whose variable names are listed (``whosmat``)."""
    if path.suffix == ".mat":
        from scipy.io import whosmat

        keys = {name for name, _, _ in whosmat(str(path))}
        return _MAT_KEYS | {"hsavctl_version"} == keys
    with np.load(path, allow_pickle=False) as npz:
        keys = set(npz.files)
    return _NPZ_KEYS <= keys <= _NPZ_KEYS | {"hsavctl_version"}


def check_out_target(path: Path) -> None:
    """Nothing at ``path``, or a linear model's ``.npz`` or ``.mat`` that hsavctl wrote, which may
    be replaced.

    Raises:
        OutputError: a folder, a link, a FIFO or other special file, or any other file.
    """
    from hsavctl.errors import OutputError

    path = Path(path)
    if not os.path.lexists(path):
        return
    what = ("a link" if path.is_symlink() else "a folder" if path.is_dir() else
            "a special file (a FIFO, device or socket)" if not path.is_file() else None)
    if what is None:
        try:
            if path.stat().st_size <= _OUT_MAX_BYTES and _written_by_hsavctl(path):
                return
        except Exception:  # noqa: BLE001 - not such an archive (BadZipFile, ValueError, OSError...): not ours
            pass
        what = "a file hsavctl did not write"
    raise OutputError(f"--out {path}: is {what}; it is left untouched: give a new file name ending in {path.suffix}")
