"""``figure-networks.png``: each RBF network of the kinds with networks against the simulated
plant's function it stands for (docs/design-choices.md), the controls split into the networks'
part and the feedback part, the relative approximation error and the networks' share of the
control. :func:`hsavctl.report.figures.write_run_figures` writes it.
"""

from __future__ import annotations

import numpy as np

from hsavctl.report.panels import ACTUAL_COLOUR, DEG, Panel, Series, _col, _grid_figure, _status_note
from hsavctl.report.run_data import RunData

__all__ = ["networks_figure", "NETWORK_PANELS", "NETWORKS_LAYOUT"]


REL_ERROR_FLOOR = 1e-6  # the relative error panel's floor (at trim the fit is exact: 1e-16)


def _relative_error(net: str, unit: str):
    def values(r: RunData):
        err, true = f"{net}_error_{unit}", f"{net}_true_{unit}"
        if not r.has(err, true):
            return None
        return np.maximum(np.abs(r.columns[err]) / np.maximum(np.abs(r.columns[true]), 1e-300), REL_ERROR_FLOOR)
    return values


def _share(terms: str, total: str):
    """|change of the terms part| / (|its change| + |feedback part|): the terms part's change from
    the first sample (at trim it holds the trim value, and the feedback part total - terms is 0)."""
    def values(r: RunData):
        if not r.has(terms, total):
            return None
        t = np.abs(r.columns[terms] - r.columns[terms][0])
        fb = np.abs(r.columns[total] - r.columns[terms])
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(t + fb > 0.0, t / (t + fb), np.nan)
    return values


def _feedback(terms: str, total: str, scale: float = 1.0):
    return lambda r: (r.columns[total] - r.columns[terms]) * scale if r.has(terms, total) else None


# network: (what it stands for, its column suffix, the axis's unit, the factor to it)
_NETWORK_TERMS = {"gf1": (r"f_1/g_1", "rad", "deg", DEG), "g1": (r"1/g_1", "s", "s", 1.0),
                  "gf3": (r"f_3/g_3", "rad", "deg", DEG), "g3": (r"1/g_3", "s2", "s$^2$", 1.0)}


def _network_panel(net: str) -> Panel:
    what, suffix, unit, factor = _NETWORK_TERMS[net]
    return Panel(rf"{net} network vs the plant's ${what}$", rf"${what}$ [{unit}]", (
        Series("actual", rf"network $\hat W_{{{net}}}^T\xi$", _col(f"{net}_output_{suffix}", factor)),
        Series("reference", rf"plant ${what}$", _col(f"{net}_true_{suffix}", factor))))


NETWORK_PANELS: dict[str, Panel] = {
    **{net: _network_panel(net) for net in _NETWORK_TERMS},
    "x2_split": Panel(r"Virtual control $\bar x_2$: networks vs feedback", r"[deg]", (
        Series("actual", r"networks $-\hat{gf}_1 + \hat g_1 \dot\gamma_d$", _col("virtual_pitch_angle_terms_rad", DEG)),
        Series("reference", r"feedback $-k_1 S_1$", _feedback("virtual_pitch_angle_terms_rad",
                                                               "virtual_pitch_angle_rad", DEG)))),
    "elev_split": Panel(r"Elevator command: networks vs feedback", r"[deg]", (
        Series("actual", r"networks $-\hat{gf}_3 + \hat g_3 \dot z_3$", _col("elevator_cmd_terms_rad", DEG)),
        Series("reference", r"feedback $-k_3 S_3$", _feedback("elevator_cmd_terms_rad", "elevator_cmd_rad", DEG)))),
    "rel_error": Panel("Relative approximation error |network - plant| / |plant| (floor 1e-6)", "[-]", (
        Series("actual", "gf1", _relative_error("gf1", "rad")),
        Series("reference", "g1", _relative_error("g1", "s")),
        Series("command", "gf3", _relative_error("gf3", "rad")),
        Series("other", "g3", _relative_error("g3", "s2"))), log_when_wide=True),
    "share": Panel("Networks' share of the control's change from trim",
                   r"|$\Delta$networks| / (|$\Delta$networks| + |feedback|)", (
        Series("actual", r"in $\bar x_2$", _share("virtual_pitch_angle_terms_rad", "virtual_pitch_angle_rad")),
        Series("reference", "in the elevator", _share("elevator_cmd_terms_rad", "elevator_cmd_rad")))),
}
NETWORKS_LAYOUT = (("gf1", "g1"), ("gf3", "g3"), ("x2_split", "elev_split"), ("rel_error", "share"))


def networks_figure(run: RunData, *, title: str | None = None):
    """The networks judged (docs/design-choices.md): each network's output against the simulated
    plant's function it stands for along the trajectory, x2_bar and the elevator command split into
    the networks' part and the feedback part, the relative approximation error and the networks'
    share of the control."""
    return _grid_figure(NETWORKS_LAYOUT, NETWORK_PANELS, [run], [ACTUAL_COLOUR],
                        title or f"{run.scenario_name}: the networks against the plant", _status_note(run).strip())
