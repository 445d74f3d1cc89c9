# The twin of robustness-actuators.yaml: the same five controllers on the same 200 vehicles
# (seed 2000, common random numbers) and criteria, with the ideal elevator (the paper's).
#   hsavctl sweep scenarios/sweeps/robustness-actuators-ideal.yaml --no-recording
#   hsavctl summarize results/robustness-actuators-ideal
name: robustness-actuators-ideal
description: Fig. 1 on 200 uncertain vehicles with the ideal elevator, five controllers (the twin of robustness-actuators)
base: ../fig1-rate-limited.yaml
method: monte-carlo
samples: 200
seed: 2000
overrides:
  - outputs.recording=false
  - actuators.elevator_model=ideal           # the ideal elevator: no rate limit, no lag
  - actuators.elevator_rate_max_deg_s=null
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
