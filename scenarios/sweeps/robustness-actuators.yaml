# The robustness study of robustness-dsc-nn-vs-nominal.yaml (Fig. 1 on the same 200 uncertain
# vehicles: +-10 % on mass, I_yy, C_L, C_D, C_M(alpha) and c_e, +-15 % on density, uniform, seed
# 2000, the same criteria) behind a real elevator: a second-order servo of 50 rad/s, damping 0.7,
# +-20 deg and 60 deg/s (scenarios/fig1-rate-limited.yaml), for five controllers, each on the same
# 200 vehicles (common random numbers). Its twin robustness-actuators-ideal.yaml flies the same
# runs with the ideal elevator; docs/actuators-and-saturation.md has both tables.
#   hsavctl sweep scenarios/sweeps/robustness-actuators.yaml --no-recording
#   hsavctl summarize results/robustness-actuators
name: robustness-actuators
description: Fig. 1 on 200 uncertain vehicles behind a 50 rad/s, 60 deg/s elevator, five controllers
base: ../fig1-rate-limited.yaml
method: monte-carlo
samples: 200
seed: 2000
overrides:
  - outputs.recording=false
parameters:
  controller.kind: {values: [dsc-nn, dsc-nn-cf, dsc-nominal, backstepping, linear]}
  uncertainty.mass: {uniform: [-0.1, 0.1]}
  uncertainty.pitch_inertia: {uniform: [-0.1, 0.1]}
  uncertainty.c_l: {uniform: [-0.1, 0.1]}
  uncertainty.c_d: {uniform: [-0.1, 0.1]}
  uncertainty.c_m_alpha: {uniform: [-0.1, 0.1]}
  uncertainty.c_e: {uniform: [-0.1, 0.1]}
  uncertainty.density: {uniform: [-0.15, 0.15]}
criteria:                                   # those of robustness-dsc-nn-vs-nominal.yaml
  altitude_final_error_ft: {max: 20}
  altitude_overshoot_pct: {max: 5}
  elevator_max_abs_after_1s_deg: {max: 5}
  velocity_max_abs_error_ft_s: {max: 25}
require_pass_rate: 0.9
