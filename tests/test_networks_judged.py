"""The networks judged (docs/design-choices.md, "Do the networks learn?"): the recorded terms the
DSC uses against the simulated plant's own, the split of x2_bar and the elevator into terms and
feedback, and the figures a report draws for each controller kind."""

from __future__ import annotations

import numpy as np
import pytest

import hsavctl
from conftest import REPO

TERMS = (("gf1", "rad"), ("g1", "s"), ("gf3", "rad"), ("g3", "s2"))


def _run(name: str, overrides: dict | None = None):
    return hsavctl.simulate(hsavctl.load_scenario(REPO / "scenarios" / name,
                                                  {"simulation.duration_s": 2, **(overrides or {})}))


def test_dsc_nn_terms_start_on_the_plant_and_the_split_is_the_laws():
    run = _run("fig1-altitude-step.yaml")
    c = run.columns
    for net, unit in TERMS:  # the initial weights fit the nominal model exactly at trim
        out, true = c[f"{net}_output_{unit}"], c[f"{net}_true_{unit}"]
        assert out[0] == pytest.approx(true[0], rel=1e-9)
        np.testing.assert_array_equal(c[f"{net}_error_{unit}"], out - true)
    k = run.scenario.controller.altitude
    np.testing.assert_allclose(c["virtual_pitch_angle_rad"] - c["virtual_pitch_angle_terms_rad"], -k.k1 * c["s1_rad"],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(c["elevator_cmd_rad"] - c["elevator_cmd_terms_rad"], -k.k3 * c["s3_rad_s"],
                               rtol=0, atol=1e-12)
    # The leak: g1's output falls as exp(-Gamma sigma t) while S1 gamma_d' is small (2 s: 10 %).
    assert c["g1_output_s"][-1] / c["g1_output_s"][0] == pytest.approx(np.exp(-50 * 0.001 * 2.0), rel=2e-3)


def test_dsc_nominal_uses_the_plants_own_terms_unless_the_plant_is_uncertain():
    exact = _run("fig1-dsc-nominal.yaml").columns
    for net, unit in TERMS:
        np.testing.assert_allclose(exact[f"{net}_output_{unit}"], exact[f"{net}_true_{unit}"], rtol=1e-12, atol=0)
    off = _run("fig1-dsc-nominal.yaml", {"uncertainty.c_l": 0.1}).columns
    # 1/g1 scales with 1 / C_L: the plant's is 1/1.1 of the nominal model's the controller uses.
    np.testing.assert_allclose(off["g1_true_s"] / off["g1_output_s"], 1 / 1.1, rtol=1e-9)


def test_kinds_without_networks_record_no_terms():
    c = _run("fig1-linear.yaml").columns
    for net, unit in TERMS:
        assert f"{net}_output_{unit}" not in c and f"{net}_error_{unit}" not in c  # derived where the terms are
        assert np.all(c[f"{net}_true_{unit}"] != 0)  # the plant's functions exist for every run
    assert "virtual_pitch_angle_terms_rad" not in c and "elevator_cmd_terms_rad" not in c


@pytest.mark.parametrize("name, figures", [
    # figure-law.png: the law's own columns that the other figures do not draw (z2, z3, its integrators...)
    ("fig1-altitude-step.yaml", {"figure-response.png", "figure-internals.png", "figure-networks.png",
                                 "figure-law.png"}),
    ("fig1-backstepping.yaml", {"figure-response.png", "figure-internals.png", "figure-law.png"}),
    ("fig1-linear.yaml", {"figure-response.png", "figure-law.png"}),
])
def test_a_report_draws_the_figures_its_kind_has_signals_for(tmp_path, name, figures):
    pytest.importorskip("matplotlib")
    from hsavctl.report.figures import internals_figure, load_run, write_run_figures

    folder = hsavctl.write_run(_run(name), tmp_path, recording=False)
    written = write_run_figures(folder)
    assert {p.name for p in written} == figures
    if "figure-internals.png" in figures:
        n_panels = len(internals_figure(load_run(folder)).axes)
        assert n_panels == (6 if "figure-networks.png" in figures else 4)


def test_a_velocity_step_report_notes_the_papers_throttle(tmp_path):
    pytest.importorskip("matplotlib")
    from hsavctl.report.figures import load_run, paper_note

    fig2 = load_run(hsavctl.write_run(_run("fig2-velocity-step.yaml"), tmp_path, recording=False))
    note = paper_note(fig2)
    assert note.startswith("Differs from the paper's Fig. 2: its throttle reaches about 2.5, here ")
    assert "PI error in units of 5 ft/s" in note and "docs/differences-from-the-paper.md" in note
    fig1 = load_run(hsavctl.write_run(_run("fig1-altitude-step.yaml"), tmp_path, recording=False))
    assert paper_note(fig1) == ""
