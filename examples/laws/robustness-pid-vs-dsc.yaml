# The Fig. 1 altitude step flown by the PID of pid_gamma.py and by the paper's dsc-nn, on the 200
# uncertain vehicles of scenarios/sweeps/robustness-dsc-nn-vs-nominal.yaml (the same seed, box and
# criteria: common random numbers), with the paired comparison of the two laws.
#   hsavctl sweep robustness-pid-vs-dsc.yaml --no-recording
#   hsavctl summarize results/robustness-pid-vs-dsc
name: robustness-pid-vs-dsc
description: Fig. 1 on 200 uncertain vehicles, a PID law of one's own against dsc-nn
base: pid-gamma.yaml
method: monte-carlo
samples: 200
seed: 2000
overrides:
  - outputs.recording=false
parameters:
  controller.kind: {values: [./pid_gamma.py:PidGamma, dsc-nn]}
  uncertainty.mass: {uniform: [-0.1, 0.1]}
  uncertainty.pitch_inertia: {uniform: [-0.1, 0.1]}
  uncertainty.c_l: {uniform: [-0.1, 0.1]}
  uncertainty.c_d: {uniform: [-0.1, 0.1]}
  uncertainty.c_m_alpha: {uniform: [-0.1, 0.1]}
  uncertainty.c_e: {uniform: [-0.1, 0.1]}
  uncertainty.density: {uniform: [-0.15, 0.15]}
criteria:
  altitude_final_error_ft: {max: 20}
  altitude_overshoot_pct: {max: 5}
  elevator_max_abs_after_1s_deg: {max: 5}
  velocity_max_abs_error_ft_s: {max: 25}
require_pass_rate: 0.9
