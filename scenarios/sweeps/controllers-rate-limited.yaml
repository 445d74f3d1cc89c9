# Which controller to fly behind a real elevator? Five arms on the same 200 uncertain vehicles of
# robustness-dsc-nn-vs-nominal.yaml (+-10 % on mass, I_yy, C_L, C_D, C_M(alpha) and c_e, +-15 % on
# density, uniform, seed 2000: common random numbers), all behind the 50 rad/s, damping 0.7,
# +-20 deg, 60 deg/s second-order elevator of fig1-rate-limited.yaml, judged by the same criteria.
# Each arm's overrides apply after 'overrides'; setting controller.kind starts from that kind's
# defaults (the paper's gains). The report (per-arm table, paired tables, figures) is in
# docs/controllers-rate-limited.md.
#   hsavctl sweep scenarios/sweeps/controllers-rate-limited.yaml --no-recording
#   hsavctl summarize results/controllers-rate-limited
#   hsavctl report results/controllers-rate-limited
name: controllers-rate-limited
description: Fig. 1 behind a 50 rad/s, 60 deg/s elevator on 200 uncertain vehicles, five controllers paired
base: ../fig1-rate-limited.yaml
method: monte-carlo
samples: 200
seed: 2000
overrides:
  - outputs.recording=false
arms:
  dsc-nn: [controller.kind=dsc-nn]                  # the paper's adaptive DSC
  dsc-nn-cf: [controller.kind=dsc-nn-cf]            # with command-filtered saturation compensation
  backstepping: [controller.kind=backstepping]
  linear: [controller.kind=linear]                  # LQR at the nominal trim
  tuned:                                            # the dsc-nn gains of fig1-tuned.yaml
    - controller.kind=dsc-nn
    - "controller.altitude={k1: 40.35564490562032, k2: 1.345318093832269, k3: 2.4057622347615357, tau2_s: 0.0020009427943312587, tau3_s: 0.014771105339502242, k_h: 0.4999938430820441}"
    - "controller.networks={gf1: {gain: 15.685120544905956, sigma: 0.00019209203314953446}, g1: {gain: 7.25800101329588, sigma: 0.01978590839945208}, gf3: {gain: 1.0224480919523231, sigma: 0.024900131354778927}, g3: {gain: 21.622507876299156, sigma: 0.002443993148073936}}"
parameters:
  uncertainty.mass: {uniform: [-0.1, 0.1]}
  uncertainty.pitch_inertia: {uniform: [-0.1, 0.1]}
  uncertainty.c_l: {uniform: [-0.1, 0.1]}
  uncertainty.c_d: {uniform: [-0.1, 0.1]}
  uncertainty.c_m_alpha: {uniform: [-0.1, 0.1]}
  uncertainty.c_e: {uniform: [-0.1, 0.1]}
  uncertainty.density: {uniform: [-0.15, 0.15]}
criteria:                                           # those of robustness-dsc-nn-vs-nominal.yaml
  altitude_final_error_ft: {max: 20}
  altitude_overshoot_pct: {max: 5}
  elevator_max_abs_after_1s_deg: {max: 5}
  velocity_max_abs_error_ft_s: {max: 25}
pairs:                                              # each against the paper's dsc-nn, and cf against tuned
  - [dsc-nn-cf, dsc-nn]
  - [backstepping, dsc-nn]
  - [linear, dsc-nn]
  - [tuned, dsc-nn]
  - [dsc-nn-cf, tuned]
  - [dsc-nn-cf, linear]
require_pass_rate: 0.9
