"""The declaration tables (hsavctl/declarations.py): the constants, the packing and the columns
derived from them are the layout the core had before (the state's order is part of the results),
and a signal added to the table alone reaches the Parquet file and the Rerun recording."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

from conftest import REPO
from hsavctl import declarations as D
from hsavctl import numba_cache
from hsavctl.control import layout as L
from hsavctl.declare import Entry, Layout, Signal, aux_constants
from hsavctl.sim import columns, core, driver
from hsavctl.vehicle import layout as P

# The closed-loop state's indices as they were numbered by hand before the tables.
OLD_STATE = {"V": 0, "GAMMA": 1, "H": 2, "ALPHA": 3, "Q": 4, "BETA": 5, "BETA_DOT": 6, "H_REF": 7, "H_REF_D1": 8,
             "H_REF_D2": 9, "V_REF": 10, "V_REF_D1": 11, "V_REF_D2": 12, "Z2": 13, "Z3": 14, "V_INT": 15,
             "H_INT": 16, "DELAY0": 17, "ELEV_ACT": 22, "THR_ACT": 23, "N_FIXED": 24, "N_PLANT": 7, "N_MEAS": 5}
# The parameters of c before (their positions are free; the integer ones left c).
OLD_CTRL_SCALARS = ("K1 K2 K3 TAU2 TAU3 K_H GAMMA_GF1 GAMMA_G1 GAMMA_GF3 GAMMA_G3 SIGMA1 SIGMA2 SIGMA3 SIGMA4 KP KI "
                    "V_ERR_SCALE THROTTLE_FF ELEV_MIN ELEV_MAX THR_MIN THR_MAX FILTER_WN FILTER_ZETA X1_CENTRE "
                    "X2_CENTRE X3_CENTRE X1_HALF X2_HALF X3_HALF INV_ETA2_GF1 INV_ETA2_G1 INV_ETA2_GF3 INV_ETA2_G3 "
                    "ELEV_TRIM THR_TRIM H_TRIM V_TRIM GAMMA_D_MAX NOISE_RATE DELAY_S ELEV_RATE_MAX THR_RATE_MAX "
                    "ACT_TAU").split()
# Appended since (the actuator models and dsc-nn-cf: docs/actuators-and-saturation.md).
NEW_CTRL_SCALARS = ("ELEV_MODEL THR_MODEL ELEV_WN ELEV_ZETA THR_WN THR_ZETA CF_THETA_RANGE CF_Q_MAX CF_A_MAX "
                    "K_AW").split()
NEW_AUX = ("A_ELEV_RATE", "A_THR_CMD_RATE", "A_XI1", "A_XI2", "A_XI3", "A_OUT_GF1", "A_OUT_G1", "A_OUT_GF3",
           "A_OUT_G3", "A_Z3_DOT")
_TERMS = (("gf1", "rad"), ("g1", "s"), ("gf3", "rad"), ("g3", "s2"))
NEW_COLUMNS = {"elevator_rate_rad_s": "A_ELEV_RATE", "throttle_cmd_rate_1_s": "A_THR_CMD_RATE", "xi1_rad": "A_XI1",
               "xi2_rad": "A_XI2", "xi3_rad_s": "A_XI3",
               **{f"{n}_output_{u}": f"A_OUT_{n.upper()}" for n, u in _TERMS},
               **{f"{n}_true_{u}": f"true_term:{k}" for k, (n, u) in enumerate(_TERMS)},
               **{f"{n}_error_{u}": f"diff:{n}_output_{u},{n}_true_{u}" for n, u in _TERMS},
               "z3_rate_rad_s2": "A_Z3_DOT",
               "virtual_pitch_angle_terms_rad": "terms:gf1_output_rad,g1_output_s,flight_path_angle_ref_rate_rad_s",
               "elevator_cmd_terms_rad": "terms:gf3_output_rad,g3_output_s2,z3_rate_rad_s2"}
OLD_INTS_IN_C = ("N_GF1", "N_G1", "N_GF3", "N_G3", "PROF_H", "PROF_V", "NOISE_OFF", "NOISE_N")
OLD_AUX = ("A_ELEV A_ELEV_CMD A_THR_CMD A_THR_CMD_RAW A_GAMMA_D A_GAMMA_D_DOT A_S1 A_S2 A_S3 A_X2BAR A_X3BAR "
           "A_H_CMD A_V_CMD A_V_ERR A_ELEV_SAT A_THR_SAT").split()
# Each column's source before (sim/columns.py _SOURCE), by name, in the Parquet order of then.
OLD_COLUMNS = {
    "time_s": "time", "altitude_ft": "H", "velocity_ft_s": "V", "flight_path_angle_rad": "GAMMA",
    "angle_of_attack_rad": "ALPHA", "pitch_angle_rad": "sum", "pitch_rate_rad_s": "Q", "throttle": "BETA",
    "throttle_rate_1_s": "BETA_DOT", "elevator_rad": "A_ELEV", "elevator_cmd_rad": "A_ELEV_CMD",
    "throttle_cmd": "A_THR_CMD", "throttle_cmd_raw": "A_THR_CMD_RAW", "altitude_cmd_ft": "A_H_CMD",
    "velocity_cmd_ft_s": "A_V_CMD", "altitude_ref_ft": "H_REF", "altitude_ref_rate_ft_s": "H_REF_D1",
    "velocity_ref_ft_s": "V_REF", "flight_path_angle_ref_rad": "A_GAMMA_D",
    "flight_path_angle_ref_rate_rad_s": "A_GAMMA_D_DOT", "velocity_error_ft_s": "A_V_ERR", "s1_rad": "A_S1",
    "s2_rad": "A_S2", "s3_rad_s": "A_S3", "z2_rad": "Z2", "z3_rad_s": "Z3", "virtual_pitch_angle_rad": "A_X2BAR",
    "virtual_pitch_rate_rad_s": "A_X3BAR", "velocity_error_integral_s": "V_INT",
    "altitude_error_integral_ft_s": "H_INT", "mach": "mach", "elevator_saturated": "A_ELEV_SAT",
    "throttle_saturated": "A_THR_SAT", "velocity_measured_ft_s": "A_MEAS0+0",
    "flight_path_angle_measured_rad": "A_MEAS0+1", "altitude_measured_ft": "A_MEAS0+2",
    "angle_of_attack_measured_rad": "A_MEAS0+3", "pitch_rate_measured_rad_s": "A_MEAS0+4",
    "gf1_weight_norm": "weight_norm:0", "g1_weight_norm": "weight_norm:1", "gf3_weight_norm": "weight_norm:2",
    "g3_weight_norm": "weight_norm:3"}


def test_the_state_keeps_the_order_it_had():
    got = {name: getattr(P if name in D.PLANT or name == "N_PLANT" else L, name) for name in OLD_STATE}
    assert got == OLD_STATE
    assert [getattr(P, n) for n in ("V", "GAMMA", "H", "ALPHA", "Q", "BETA", "BETA_DOT")] == list(range(7))
    assert core.MEAS_STATE == (P.V, P.GAMMA, P.H, P.ALPHA, P.Q)


def test_the_linearisation_names_the_states_as_before():
    old = ["velocity_ft_s", "flight_path_angle_rad", "altitude_ft", "angle_of_attack_rad", "pitch_rate_rad_s",
           "throttle", "throttle_rate_1_s", "altitude_ref_ft", "altitude_ref_d1_ft_s", "altitude_ref_d2_ft_s2",
           "velocity_ref_ft_s", "velocity_ref_d1_ft_s2", "velocity_ref_d2_ft_s3", "z2_rad", "z3_rad_s",
           "velocity_error_integral_s", "altitude_error_integral_ft_s", "delay_velocity_ft_s",
           "delay_flight_path_angle_rad", "delay_altitude_ft", "delay_angle_of_attack_rad", "delay_pitch_rate_rad_s",
           "elevator_actuator_rad", "throttle_actuator"]
    assert [e.label for e in L.STATE.fixed] == old
    scale = {e.label: e.scale for e in L.STATE.fixed}
    assert (scale["altitude_ft"], scale["delay_altitude_ft"], scale["velocity_ref_d2_ft_s3"]) == (100.0, 100.0, 0.1)


def test_typical_sizes_are_the_ones_before():
    want = np.full(30, 1e-2)
    want[[0, 2, 7, 8, 9, 10, 11, 12, 16, 17, 19]] = 1.0  # ft, ft/s, ft s: V, h, the filters, h_int, delayed V, h
    np.testing.assert_array_equal(driver.typical_sizes(30), want)


def test_c_holds_the_same_parameters_and_no_integers():
    scalars = {name: getattr(L, name) for name in OLD_CTRL_SCALARS + NEW_CTRL_SCALARS}
    assert sorted(scalars.values()) == list(range(L.N_CTRL))  # each once, before the blocks
    assert (L.C_NOMINAL, L.C_LQR_K - L.C_NOMINAL, L.C_X_TRIM - L.C_LQR_K) == (L.N_CTRL, P.N_PARAMS, 2 * L.N_LQR)
    assert L.CTRL.end == L.C_X_TRIM + P.N_PLANT
    assert not [name for name in OLD_INTS_IN_C if hasattr(L, name)]


def test_aux_slots_and_the_recorded_columns_are_the_ones_before():
    assert L.N_AUX == 21 + len(NEW_AUX) and sorted(getattr(L, a) for a in OLD_AUX) + list(
        range(L.A_MEAS0, L.A_MEAS0 + 5)) == sorted(range(21))
    assert sorted(getattr(L, a) for a in NEW_AUX) == list(range(21, L.N_AUX))  # appended
    assert list(columns.COLUMNS) == list(OLD_COLUMNS) + list(NEW_COLUMNS)
    assert core.N_COLS == core.COL_TRUE + 4 and core.COL_TRUE == core.COL_MACH + 1
    for name, src in {**OLD_COLUMNS, **NEW_COLUMNS}.items():
        got = columns._SOURCE[name]
        if src == "time":
            assert got == core.COL_TIME
        elif src == "mach":
            assert got == core.COL_MACH
        elif src == "sum":
            assert got == ("sum", "flight_path_angle_rad", "angle_of_attack_rad")
        elif src.startswith(("diff:", "terms:")):
            kind, _, args = src.partition(":")
            assert got == (kind, *args.split(","))
        elif src.startswith("weight_norm:"):
            assert got == core.COL_WNORM + int(src[-1])
        elif src.startswith("true_term:"):
            assert got == core.COL_TRUE + int(src[-1])
        elif src.startswith("A_"):
            base, _, k = src.partition("+")
            assert got == core.COL_AUX + core.OUT_AUX.index(getattr(L, base) + int(k or 0)), name
        else:
            assert got == core.COL_STATE + core.OUT_STATE.index(OLD_STATE[src]), name
    assert {u for u, _ in columns.COLUMNS.values()} <= {"s", "ft", "ft/s", "rad", "rad/s", "1", "1/s", "ft*s", "s^2",
                                                       "rad/s^2"}


def test_build_problem_packs_c_y0_and_the_integer_sizes(winged_cone):
    from hsavctl.config.loader import load_scenario_and_vehicle

    scen, veh = load_scenario_and_vehicle(REPO / "scenarios/fig1-altitude-step.yaml",
                                          ["sensors.noise.altitude_ft=0.5", "sensors.sample_rate_hz=10",
                                           "simulation.duration_s=2"])
    prob = driver.build_problem(scen, veh)
    c, y0, sizes = prob.ctrl, prob.y0, prob.law.sizes
    a = scen.controller.altitude
    assert (c[L.K1], c[L.K2], c[L.K3], c[L.K_H]) == (a.k1, a.k2, a.k3, a.k_h)
    assert c[L.GAMMA_D_MAX] == math.sin(math.radians(a.max_flight_path_angle_ref_deg))
    assert c[L.THROTTLE_FF] == c[L.C_X_TRIM + P.BETA]  # the nominal trim throttle
    np.testing.assert_array_equal(c[L.C_NOMINAL:L.C_NOMINAL + P.N_PARAMS], prob.nominal)
    nets = scen.controller.networks
    assert (sizes.n_gf1, sizes.n_g1, sizes.n_gf3, sizes.n_g3) == tuple(getattr(nets, n).nodes for n in D.NETWORKS)
    assert all(isinstance(v, int) for v in sizes)
    assert sizes.prof_h == L.CTRL.end and sizes.noise_n == 21 and sizes.noise_off + 5 * 21 == c.size
    assert y0.size == L.N_FIXED + sum(sizes[4:8]) and sizes.ext == 0  # no optional block (declarations.OPTIONAL)
    np.testing.assert_array_equal(y0[L.DELAY0:L.DELAY0 + 5], y0[[P.V, P.GAMMA, P.H, P.ALPHA, P.Q]])
    assert (y0[L.H_REF], y0[L.Z2], y0[L.ELEV_ACT]) == (prob.trim.altitude_ft, prob.trim.pitch_angle_rad,
                                                     prob.trim.elevator_rad)


def test_the_envelope_is_packed_as_before(winged_cone):
    from conftest import make_scenario

    scen = make_scenario(simulation={"divergence": {"max_abs_angle_of_attack_deg": 8.0, "altitude_band_ft": 3000.0,
                                                    "velocity_band_ft_s": 500.0}})
    prob = driver.build_problem(scen, winged_cone)
    h, v = prob.trim.altitude_ft, prob.trim.velocity_ft_s
    assert (core.E_ALPHA_MAX, core.E_H_MIN, core.E_H_MAX, core.E_V_MIN, core.E_V_MAX, core.N_ENVELOPE) == tuple(range(6))
    assert list(prob.envelope) == [math.radians(8.0), h - 3000.0, h + 3000.0, v - 500.0, v + 500.0]


def test_a_bad_table_is_refused():
    with pytest.raises(ValueError, match="repeated names"):
        Layout([Entry("A", "1", "a"), Entry("A", "1", "again")])
    with pytest.raises(ValueError, match="must follow every fixed entry"):
        Layout([Entry("W", "1", "w", size=None), Entry("A", "1", "a")])
    with pytest.raises(ValueError, match="does not declare"):
        L.STATE.recorded([Signal("x_ft", "ft", "x", state="NO_SUCH_STATE")])
    with pytest.raises(ValueError, match="not contiguous"):
        aux_constants([Signal("a", "1", "a", aux="A_A", group="G"), Signal("b", "1", "b", aux="A_B"),
                       Signal("c", "1", "c", aux="A_C", group="G")])


def test_the_numba_cache_key_covers_the_tables():
    hashed = {p.relative_to(numba_cache.PACKAGE).as_posix() for p in numba_cache.compiled_sources()}
    assert {"declarations.py", "declare.py", "control/layout.py", "vehicle/layout.py", "sim/records.py",
            "sim/tableaux.py"} <= hashed


NEW_SIGNAL = ('    Signal("altitude_ref_accel_ft_s2", "ft/s^2", "second derivative of the filtered altitude '
              'reference", state="H_REF_D2", rerun=True),\n')


def test_a_signal_added_to_the_declaration_alone_reaches_parquet_and_rerun(tmp_path):
    """A copy of the package with one line added to SIGNALS (recording a state that was not
    recorded), run by the real CLI in a process of its own: the column is in the Parquet file with
    its unit and in the recording at /signals/<column>, and it is h_d'' (the derivative of h_d')."""
    from rerun.chunk import RrdReader

    pkg = tmp_path / "src" / "hsavctl"
    shutil.copytree(REPO / "hsavctl", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    decl = pkg / "declarations.py"
    text = decl.read_text()
    anchor = '    *(Signal(f"{n}_weight_norm"'
    assert text.count(anchor) == 1
    decl.write_text(text.replace(anchor, NEW_SIGNAL + anchor))
    scen = tmp_path / "step.yaml"
    scen.write_text((REPO / "scenarios/fig1-altitude-step.yaml").read_text())
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(pkg.parent), HSAVCTL_CACHE_DIR=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-m", "hsavctl", "run", str(scen), "--out", "out", "--set",
                        "simulation.duration_s=4", "--set", "controller={kind: open-loop}"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    run = tmp_path / "out" / "fig1-altitude-step"
    table = pq.read_table(run / "timeseries.parquet")
    want = list(OLD_COLUMNS) + list(NEW_COLUMNS)
    want.insert(want.index("gf1_weight_norm"), "altitude_ref_accel_ft_s2")  # where the line went
    assert table.column_names == want
    field = table.schema.field("altitude_ref_accel_ft_s2")
    assert field.metadata[b"unit"] == b"ft/s^2"
    t = table.column("time_s").to_numpy()
    acc = table.column("altitude_ref_accel_ft_s2").to_numpy()
    rate = table.column("altitude_ref_rate_ft_s").to_numpy()
    # The third-order command filter starts with h_d''' = wn^3 (h_c - h_d) = 0.4^3 x 2000 ft = 128 ft/s^3.
    assert acc[0] == 0.0 and acc[1] / t[1] == pytest.approx(128.0, rel=1e-2)
    mid = np.gradient(rate, t)[5:-5]
    np.testing.assert_allclose(acc[5:-5], mid, rtol=0, atol=1e-3 * np.abs(acc).max())
    chunks = list(RrdReader(run / "recording.rrd").stream())
    logged = [ch for ch in chunks if ch.entity_path == "/signals/altitude_ref_accel_ft_s2" and not ch.is_static]
    values = np.concatenate([ch.to_record_batch().column("Scalars:scalars").flatten().to_numpy() for ch in logged])
    np.testing.assert_array_equal(np.sort(values), np.sort(acc))


# The packed vehicle parameters p as they were numbered by hand before the table VEHICLE.
OLD_VEHICLE = ("MASS IYY AREA CHORD R_EARTH MU RHO0 SCALE_HEIGHT CL0 CL1 CD0 CD1 CD2 CT_LO0 CT_LO1 CT_HI0 CT_HI1 "
               "CMA0 CMA1 CMA2 CMQ0 CMQ1 CMQ2 CE ENGINE_ZETA ENGINE_WN SOS0 SOS1 SOS2").split()


def test_the_vehicle_parameters_keep_their_positions_and_values():
    import yaml

    from hsavctl.config.schema import Uncertainty
    from hsavctl.vehicle.params import Vehicle, pack

    assert {n: getattr(P, n) for n in OLD_VEHICLE} == {n: i for i, n in enumerate(OLD_VEHICLE)}
    assert P.N_PARAMS == len(OLD_VEHICLE) == L.CTRL.offset["C_LQR_K"] - L.CTRL.offset["C_NOMINAL"]
    raw = yaml.safe_load((REPO / "configs" / "vehicles" / "winged-cone.yaml").read_text())
    v = Vehicle(**raw)
    a = v.aerodynamics
    p = pack(v, Uncertainty(mass=0.1, c_l=-0.05, density=0.15, c_e=0.02))
    assert p[P.MASS] == v.mass_slug * 1.1
    assert p[P.RHO0] == v.atmosphere.sea_level_density_slug_ft3 * 1.15
    assert (p[P.CL0], p[P.CL1]) == tuple(c * 0.95 for c in a.lift_alpha)
    assert p[P.CE] == a.elevator_effectiveness * 1.02
    assert p[P.CD2] == a.drag_alpha[2]  # no drag uncertainty asked for
    assert (p[P.SOS0], p[P.SOS1], p[P.SOS2]) == tuple(v.atmosphere.speed_of_sound_ft_s)
    assert p[P.ENGINE_WN] == v.engine.natural_frequency_rad_s
