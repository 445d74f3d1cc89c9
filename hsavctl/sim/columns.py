"""The time-series columns: names (with units), units and one-line descriptions, and the mapping
from the core's output rows to them. The single source for Parquet, Rerun and reports."""

from __future__ import annotations

import numpy as np

from hsavctl.control import layout as L
from hsavctl.sim import core
from hsavctl.vehicle import layout as P

# name: (unit, description, source column in the core's rows, or None when derived)
COLUMNS: dict[str, tuple[str, str]] = {
    "time_s": ("s", "simulated time"),
    "altitude_ft": ("ft", "altitude h"),
    "velocity_ft_s": ("ft/s", "velocity V"),
    "flight_path_angle_rad": ("rad", "flight-path angle gamma"),
    "angle_of_attack_rad": ("rad", "angle of attack alpha"),
    "pitch_angle_rad": ("rad", "pitch angle theta = gamma + alpha"),
    "pitch_rate_rad_s": ("rad/s", "pitch rate q"),
    "throttle": ("1", "engine throttle setting beta"),
    "throttle_rate_1_s": ("1/s", "engine throttle rate betadot"),
    "elevator_rad": ("rad", "applied elevator deflection delta_e (what the actuator delivers, inside its limits)"),
    "elevator_cmd_rad": ("rad", "elevator commanded by the controller (before saturation)"),
    "throttle_cmd": ("1", "applied throttle command beta_c (what the throttle channel delivers, inside its limits)"),
    "throttle_cmd_raw": ("1", "throttle command before saturation"),
    "altitude_cmd_ft": ("ft", "unfiltered altitude command"),
    "velocity_cmd_ft_s": ("ft/s", "unfiltered velocity command"),
    "altitude_ref_ft": ("ft", "filtered altitude reference h_d"),
    "altitude_ref_rate_ft_s": ("ft/s", "derivative of the filtered altitude reference"),
    "velocity_ref_ft_s": ("ft/s", "filtered velocity reference V_d"),
    "flight_path_angle_ref_rad": ("rad", "flight-path angle demand gamma_d from guidance (paper eq. 7)"),
    "flight_path_angle_ref_rate_rad_s": ("rad/s", "time derivative of gamma_d"),
    "velocity_error_ft_s": ("ft/s", "velocity tracking error V_d - V"),
    "s1_rad": ("rad", "DSC surface error S1 = x1 - gamma_d"),
    "s2_rad": ("rad", "DSC surface error S2 = x2 - z2"),
    "s3_rad_s": ("rad/s", "DSC surface error S3 = x3 - z3"),
    "z2_rad": ("rad", "first DSC filter state z2"),
    "z3_rad_s": ("rad/s", "second DSC filter state z3"),
    "virtual_pitch_angle_rad": ("rad", "virtual control x2_bar (paper eq. 17)"),
    "virtual_pitch_rate_rad_s": ("rad/s", "virtual control x3_bar (paper eq. 23)"),
    "velocity_error_integral_s": ("s", "integral of the scaled velocity error e_V"),
    "altitude_error_integral_ft_s": ("ft*s", "integral of the altitude error h_d - h (linear controller)"),
    "mach": ("1", "Mach number V / a(h)"),
    "elevator_saturated": ("1", "1 while the elevator command exceeds its limits"),
    "throttle_saturated": ("1", "1 while the throttle command exceeds its limits"),
    "velocity_measured_ft_s": ("ft/s", "velocity the controller sees (after delay and noise)"),
    "flight_path_angle_measured_rad": ("rad", "flight-path angle the controller sees"),
    "altitude_measured_ft": ("ft", "altitude the controller sees"),
    "angle_of_attack_measured_rad": ("rad", "angle of attack the controller sees"),
    "pitch_rate_measured_rad_s": ("rad/s", "pitch rate the controller sees"),
    "elevator_rate_rad_s": ("rad/s", "elevator rate the actuator delivers (0 for the ideal model)"),
    "throttle_cmd_rate_1_s": ("1/s", "rate of the throttle command the throttle channel delivers (0 for the ideal model)"),
    "xi1_rad": ("rad", "dsc-nn-cf compensating signal xi1 (S1 - xi1 is what the update laws see)"),
    "xi2_rad": ("rad", "dsc-nn-cf compensating signal xi2"),
    "xi3_rad_s": ("rad/s", "dsc-nn-cf compensating signal xi3 (S3 - xi3 is what the update laws see)"),
    "gf1_weight_norm": ("1", "Euclidean norm of the W_gf1 weights"),
    "g1_weight_norm": ("1", "Euclidean norm of the W_g1 weights"),
    "gf3_weight_norm": ("1", "Euclidean norm of the W_gf3 weights"),
    "g3_weight_norm": ("1", "Euclidean norm of the W_g3 weights"),
}

_A = core.COL_AUX


def _s(state: int) -> int:
    """The output row of a recorded state."""
    return core.COL_STATE + core.OUT_STATE.index(state)



_SOURCE = {
    "time_s": core.COL_TIME,
    "altitude_ft": _s(P.H),
    "velocity_ft_s": _s(P.V),
    "flight_path_angle_rad": _s(P.GAMMA),
    "angle_of_attack_rad": _s(P.ALPHA),
    "pitch_rate_rad_s": _s(P.Q),
    "throttle": _s(P.BETA),
    "throttle_rate_1_s": _s(P.BETA_DOT),
    "elevator_rad": _A + L.A_ELEV,
    "elevator_cmd_rad": _A + L.A_ELEV_CMD,
    "throttle_cmd": _A + L.A_THR_CMD,
    "throttle_cmd_raw": _A + L.A_THR_CMD_RAW,
    "altitude_cmd_ft": _A + L.A_H_CMD,
    "velocity_cmd_ft_s": _A + L.A_V_CMD,
    "altitude_ref_ft": _s(L.H_REF),
    "altitude_ref_rate_ft_s": _s(L.H_REF_D1),
    "velocity_ref_ft_s": _s(L.V_REF),
    "flight_path_angle_ref_rad": _A + L.A_GAMMA_D,
    "flight_path_angle_ref_rate_rad_s": _A + L.A_GAMMA_D_DOT,
    "velocity_error_ft_s": _A + L.A_V_ERR,
    "s1_rad": _A + L.A_S1,
    "s2_rad": _A + L.A_S2,
    "s3_rad_s": _A + L.A_S3,
    "z2_rad": _s(L.Z2),
    "z3_rad_s": _s(L.Z3),
    "virtual_pitch_angle_rad": _A + L.A_X2BAR,
    "virtual_pitch_rate_rad_s": _A + L.A_X3BAR,
    "velocity_error_integral_s": _s(L.V_INT),
    "altitude_error_integral_ft_s": _s(L.H_INT),
    "elevator_saturated": _A + L.A_ELEV_SAT,
    "throttle_saturated": _A + L.A_THR_SAT,
    "velocity_measured_ft_s": _A + L.A_MEAS0 + 0,
    "flight_path_angle_measured_rad": _A + L.A_MEAS0 + 1,
    "altitude_measured_ft": _A + L.A_MEAS0 + 2,
    "angle_of_attack_measured_rad": _A + L.A_MEAS0 + 3,
    "pitch_rate_measured_rad_s": _A + L.A_MEAS0 + 4,
    "mach": core.COL_MACH,
    "elevator_rate_rad_s": _A + L.A_ELEV_RATE,
    "throttle_cmd_rate_1_s": _A + L.A_THR_CMD_RATE,
    "xi1_rad": _A + L.A_XI1,
    "xi2_rad": _A + L.A_XI2,
    "xi3_rad_s": _A + L.A_XI3,
    "gf1_weight_norm": core.COL_WNORM + 0,
    "g1_weight_norm": core.COL_WNORM + 1,
    "gf3_weight_norm": core.COL_WNORM + 2,
    "g3_weight_norm": core.COL_WNORM + 3,
}


def name_columns(rows: np.ndarray) -> dict[str, np.ndarray]:
    """The named columns of the core's output (N_COLS x rows; each a contiguous float64 view)."""
    cols = {name: rows[idx] for name, idx in _SOURCE.items()}  # views: no copy of the output
    cols["pitch_angle_rad"] = cols["flight_path_angle_rad"] + cols["angle_of_attack_rad"]
    return {name: cols[name] for name in COLUMNS}
