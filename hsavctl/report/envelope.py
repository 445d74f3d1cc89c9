"""Heat maps of an envelope folder (``hsavctl envelope``): one PNG per quantity, one panel per
flight-path angle, altitude against velocity, the points that do not trim crossed out."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hsavctl.errors import InputError

__all__ = ["QUANTITIES", "is_envelope_dir", "write_envelope_report"]

TABLE = "envelope.parquet"  # the name hsavctl.analysis.grid_run writes

# Column -> (title, colour map, centred on zero).
QUANTITIES: dict[str, tuple[str, str, bool]] = {
    "alpha_deg": ("trim angle of attack [deg]", "viridis", False),
    "throttle": ("trim throttle [-]", "viridis", False),
    "elevator_deg": ("trim elevator [deg]", "coolwarm", True),
    "max_real_eigenvalue_1_s": ("largest real part of the eigenvalues [1/s]", "magma", False),
    "short_period_root1_real_1_s": ("unstable short-period root [1/s]", "magma", False),
    "short_period_root2_real_1_s": ("stable short-period root [1/s]", "viridis_r", False),
    "short_period_time_to_double_s": ("short period: time to double [s]", "viridis", False),
    "phugoid_frequency_rad_s": ("phugoid natural frequency [rad/s]", "viridis", False),
    "phugoid_damping": ("phugoid damping [-]", "coolwarm_r", True),
    "altitude_elevator_max_zero_real_1_s": ("altitude / elevator: largest real part of the zeros [1/s]",
                                            "coolwarm", True),
    "flight_path_angle_elevator_max_zero_real_1_s": (
        "flight-path angle / elevator: largest real part of the zeros [1/s]", "coolwarm", True),
    "mach": ("Mach number [-]", "viridis", False),
}


def is_envelope_dir(path: Path) -> bool:
    """Whether ``path`` is an envelope folder (it holds envelope.parquet)."""
    return (Path(path) / TABLE).is_file()


def _read(folder: Path) -> dict[str, np.ndarray]:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(folder / TABLE)
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign file (pyarrow raises ArrowInvalid, OSError...)
        raise InputError(f"{folder / TABLE}: cannot read the envelope table ({exc}); run `hsavctl envelope` "
                         "again.") from None
    cols = {name: np.asarray(table.column(name).to_pylist()) for name in table.column_names}
    need = {"altitude_ft", "velocity_ft_s", "flight_path_angle_deg", "trimmed", *QUANTITIES}
    missing = sorted(need - set(cols))
    if missing:
        raise InputError(f"{folder / TABLE}: no column(s) {missing}; is it written by `hsavctl envelope`?")
    return cols


def _heat_map(cols: dict[str, np.ndarray], name: str, path: Path) -> Path:
    from hsavctl.report.figures import matplotlib_api, new_figure, save_figure

    title, cmap, centred = QUANTITIES[name]
    from matplotlib.colors import TwoSlopeNorm

    gammas = sorted(set(cols["flight_path_angle_deg"].tolist()))
    hs = np.array(sorted(set(cols["altitude_ft"].tolist())))
    vs = np.array(sorted(set(cols["velocity_ft_s"].tolist())))
    values = cols[name].astype(float)
    # The colour range of the trimmed points (untrimmed ones are drawn clipped to it).
    finite = values[np.isfinite(values) & cols["trimmed"].astype(bool)]
    if finite.size == 0:
        finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    norm = None
    if centred and lo < 0 < hi:
        norm = TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi)
    matplotlib_api()
    fig, axes = new_figure(1, len(gammas), width_in=3.6 * len(gammas) + 1.0, height_in=3.6)
    mesh = None
    for ax, g in zip(axes[0], gammas, strict=True):
        grid = np.full((hs.size, vs.size), np.nan)
        untrimmed = []
        for i in np.flatnonzero(cols["flight_path_angle_deg"] == g):
            r, c = np.searchsorted(hs, cols["altitude_ft"][i]), np.searchsorted(vs, cols["velocity_ft_s"][i])
            grid[r, c] = values[i]
            if not cols["trimmed"][i]:
                untrimmed.append((vs[c], hs[r]))
        mesh = ax.pcolormesh(vs, hs, np.ma.masked_invalid(grid), cmap=cmap, norm=norm,
                             vmin=None if norm else lo, vmax=None if norm else hi, shading="nearest")
        if untrimmed:
            ux, uy = zip(*untrimmed, strict=True)
            ax.scatter(ux, uy, marker="x", s=40, color="black", linewidths=1.2, label="does not trim")
            ax.legend(loc="lower right", fontsize=7)
        ax.set_title(f"flight-path angle {g:g} deg", fontsize=9)
        ax.set_xlabel("velocity [ft/s]")
    axes[0][0].set_ylabel("altitude [ft]")
    fig.colorbar(mesh, ax=list(axes[0]), shrink=0.9, extend="both")
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


def write_envelope_report(folder: Path, out: Path | None = None) -> list[Path]:
    """Draw ``envelope-<quantity>.png`` for every quantity of :data:`QUANTITIES` into ``out``
    (default: the envelope folder); returns the files written."""
    folder = Path(folder)
    cols = _read(folder)
    target = Path(out) if out is not None else folder
    return [_heat_map(cols, name, target / f"envelope-{name}.png") for name in QUANTITIES]
