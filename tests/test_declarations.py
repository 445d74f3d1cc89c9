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

UNITS = {"s", "s^2", "ft", "ft/s", "ft/s^2", "ft/s^3", "rad", "rad/s", "rad/s^2", "1", "1/s", "ft*s"}  # of the columns
# The integers a law needs per run are in its record Sizes (sim/records.py), never in c.
INTS_NOT_IN_C = ("N_GF1", "N_G1", "N_GF3", "N_G3", "PROF_H", "PROF_V", "NOISE_OFF", "NOISE_N")


def _contiguous(layout) -> bool:
    """The fixed entries of ``layout`` tile [start, end) in the table's order, with no gap or overlap."""
    spans = [(layout.offset[e.name], e.size) for e in layout.fixed]
    return all(o + n == spans[i + 1][0] for i, (o, n) in enumerate(spans[:-1])) and spans[-1][0] + spans[-1][1] \
        == layout.end


def test_the_state_indices_are_unique_and_contiguous_with_the_plant_first():
    assert L.STATE.offset[L.STATE.fixed[0].name] == 0 and _contiguous(L.STATE) and L.STATE.end == L.N_FIXED
    # The plant's states come first, in the order of the model's equations (vehicle/model.py).
    assert [getattr(P, n) for n in ("V", "GAMMA", "H", "ALPHA", "Q", "BETA", "BETA_DOT")] == list(range(P.N_PLANT))
    assert all(getattr(L, e.name) == L.STATE.offset[e.name] for e in L.STATE.fixed if e.name not in D.PLANT)
    assert core.MEAS_STATE == (P.V, P.GAMMA, P.H, P.ALPHA, P.Q) and L.N_MEAS == len(core.MEAS_STATE)


def test_every_state_is_named_with_its_unit_for_the_linearisation():
    labels = [e.label for e in L.STATE.fixed]
    assert len(set(labels)) == len(labels) and all(labels)
    for e in L.STATE.fixed:
        assert e.unit and e.scale is not None and e.scale > 0 and e.typical > 0, e.name
        if e.unit != "1":
            suffix = e.unit.replace("/", "_").replace("^", "").replace("*", "_")
            assert e.label.endswith("_" + suffix), (e.label, e.unit)


def test_typical_sizes_are_the_declared_ones():
    n = L.N_FIXED + 7
    got = driver.typical_sizes(n)
    for e in L.STATE.fixed:
        o = L.STATE.offset[e.name]
        assert np.all(got[o:o + e.size] == e.typical), e.name
    assert np.all(got[L.N_FIXED:] == L.STATE.variable[0].typical)  # the per-run blocks: the law's are its own


def test_c_holds_each_parameter_once_then_its_blocks_and_no_integers():
    assert L.CTRL.offset[L.CTRL.fixed[0].name] == 0 and _contiguous(L.CTRL)
    scalars = [e for e in L.CTRL.fixed if e.size == 1 and not e.name.startswith("C_")]
    assert sorted(L.CTRL.offset[e.name] for e in scalars) == list(range(L.N_CTRL))  # each once, before the blocks
    assert L.C_NOMINAL == L.N_CTRL and L.CTRL.end == L.C_NOMINAL + P.N_PARAMS
    assert not [name for name in INTS_NOT_IN_C if hasattr(L, name)]


def test_the_aux_slots_are_contiguous_and_the_columns_are_the_declarations():
    slots = sorted(getattr(L, s.aux) for s in D.SIGNALS if s.aux is not None and s.group is None)
    grouped = {s.group for s in D.SIGNALS if s.group is not None}
    for g in grouped:
        members = [s for s in D.SIGNALS if s.group == g]
        slots += list(range(getattr(L, g + "0"), getattr(L, g + "0") + len(members)))
    assert sorted(slots) == list(range(L.N_AUX))  # every slot once
    declared = [s.column for s in D.SIGNALS if s.column is not None]
    assert list(columns.COLUMNS) == declared and len(set(declared)) == len(declared)
    assert {u for u, _ in columns.COLUMNS.values()} <= UNITS
    assert all(desc for _, desc in columns.COLUMNS.values())
    for s in (s for s in D.SIGNALS if s.column is not None):
        src = columns._SOURCE[s.column]
        if s.state is not None:
            assert src == core.COL_STATE + core.OUT_STATE.index(L.STATE.offset[s.state]), s.column
        elif s.aux is not None:
            assert src == core.COL_AUX + core.OUT_AUX.index(getattr(L, s.aux)), s.column
        elif s.computed.startswith(("sum:", "diff:", "terms:")):
            kind, _, args = s.computed.partition(":")
            assert src == (kind, *args.split(",")), s.column
    assert core.N_COLS == len({v for v in columns._SOURCE.values() if isinstance(v, int)})


def test_build_problem_packs_c_y0_and_the_integer_sizes(winged_cone):
    from hsavctl.config.loader import load_scenario_and_vehicle

    scen, veh = load_scenario_and_vehicle(REPO / "scenarios/fig1-altitude-step.yaml",
                                          ["sensors.noise.altitude_ft=0.5", "sensors.sample_rate_hz=10",
                                           "simulation.duration_s=2"])
    prob = driver.build_problem(scen, veh)
    c, y0, sizes, k = prob.ctrl, prob.y0, prob.law.sizes, prob.law.k
    a = scen.controller.altitude
    # The law's parameters k (hsavctl/law.py): a section's fields as <section>_<field>, then its design's.
    assert (k.altitude_k1, k.altitude_k2, k.altitude_k3, k.altitude_k_h) == (a.k1, a.k2, a.k3, a.k_h)
    assert k.gamma_d_max == math.sin(math.radians(a.max_flight_path_angle_ref_deg))
    assert k.throttle_ff == prob.law.trim.throttle  # the nominal trim throttle
    np.testing.assert_array_equal(c[L.C_NOMINAL:L.C_NOMINAL + P.N_PARAMS], prob.nominal)
    nets = scen.controller.networks
    nodes = tuple(getattr(nets, n).nodes for n in D.NETWORKS)
    assert prob.states.sizes == (1, 1, 1, *nodes)  # z2, z3, the PI's integral, the weights
    assert all(isinstance(v, int) for v in sizes)
    assert sizes.prof_h == L.CTRL.end and sizes.noise_n == 21 and sizes.noise_off + 5 * 21 == c.size
    assert sizes.ext == 0 and sizes.law_y == L.N_FIXED  # no optional block (declarations.OPTIONAL): the law's next
    assert y0.size == L.N_FIXED + sizes.law_n and sizes.law_n == 3 + sum(nodes)
    np.testing.assert_array_equal(y0[L.DELAY0:L.DELAY0 + 5], y0[[P.V, P.GAMMA, P.H, P.ALPHA, P.Q]])
    assert (y0[L.H_REF], y0[sizes.law_y], y0[L.ELEV_ACT]) == (prob.trim.altitude_ft, prob.trim.pitch_angle_rad,
                                                            prob.trim.elevator_rad)  # z2(0) = x2(0)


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


def test_the_generated_layout_constants_are_current():
    """control/ and vehicle/layout_constants.py are what tools/generate_layout_constants.py writes
    from the tables now, and the compile cache's key covers them."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("generate_layout_constants",
                                                  REPO / "tools" / "generate_layout_constants.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    for path, text in gen.render().items():
        assert (REPO / path).read_text() == text, f"{path}: run python tools/generate_layout_constants.py"
    hashed = {p.relative_to(numba_cache.PACKAGE).as_posix() for p in numba_cache.compiled_sources()}
    assert {"control/layout_constants.py", "vehicle/layout_constants.py"} <= hashed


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
    anchor = '    Signal("mach", "1"'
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
    # every run's columns (not those derived from a law's signals: open-loop records none)
    want = [c for c in columns.COLUMNS if all(a in columns.COLUMNS for a in _sources(c))]
    want.insert(want.index("mach"), "altitude_ref_accel_ft_s2")  # where the line went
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


def _sources(column: str) -> tuple[str, ...]:
    src = columns._SOURCE[column]
    return () if isinstance(src, int) else src[1:]


# The packed vehicle parameters p as they were numbered by hand before the table VEHICLE.
OLD_VEHICLE = ("MASS IYY AREA CHORD R_EARTH MU RHO0 SCALE_HEIGHT CL0 CL1 CD0 CD1 CD2 CT_LO0 CT_LO1 CT_HI0 CT_HI1 "
               "CMA0 CMA1 CMA2 CMQ0 CMQ1 CMQ2 CE ENGINE_ZETA ENGINE_WN SOS0 SOS1 SOS2").split()


def test_the_vehicle_parameters_keep_their_positions_and_values():
    import yaml

    from hsavctl.config.schema import Uncertainty
    from hsavctl.vehicle.params import Vehicle, pack

    assert {n: getattr(P, n) for n in OLD_VEHICLE} == {n: i for i, n in enumerate(OLD_VEHICLE)}
    assert P.N_PARAMS == len(OLD_VEHICLE) == L.CTRL.end - L.CTRL.offset["C_NOMINAL"]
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
