# Robustness in the style of Wang & Stengel's Monte-Carlo evaluation: the Fig. 1 altitude step
# flown by the paper's adaptive DSC (dsc-nn) and by the same DSC with the nominal model in place
# of the networks (dsc-nominal), on the same 200 uncertain vehicles each (common random numbers):
# +-10 % on mass, I_yy, C_L, C_D, C_M(alpha) and c_e, +-15 % on density, uniform.
#   hsavctl sweep scenarios/sweeps/robustness-dsc-nn-vs-nominal.yaml --no-recording
#   hsavctl summarize results/robustness-dsc-nn-vs-nominal
#   hsavctl report results/robustness-dsc-nn-vs-nominal
name: robustness-dsc-nn-vs-nominal
description: Fig. 1 on 200 uncertain vehicles, dsc-nn against dsc-nominal
base: ../fig1-altitude-step.yaml
method: monte-carlo
samples: 200
seed: 2000
overrides:
  - outputs.recording=false
parameters:
  controller.kind: {values: [dsc-nn, dsc-nominal]}
  uncertainty.mass: {uniform: [-0.1, 0.1]}
  uncertainty.pitch_inertia: {uniform: [-0.1, 0.1]}
  uncertainty.c_l: {uniform: [-0.1, 0.1]}
  uncertainty.c_d: {uniform: [-0.1, 0.1]}
  uncertainty.c_m_alpha: {uniform: [-0.1, 0.1]}
  uncertainty.c_e: {uniform: [-0.1, 0.1]}
  uncertainty.density: {uniform: [-0.15, 0.15]}
criteria:                                   # the Fig. 1 requirements of the core issue
  altitude_final_error_ft: {max: 20}
  altitude_overshoot_pct: {max: 5}
  elevator_max_abs_after_1s_deg: {max: 5}
  velocity_max_abs_error_ft_s: {max: 25}
require_pass_rate: 0.9
