# The PID's gains tuned by CMA-ES over +-5 % mass and C_L errors, on the first 30 s of Fig. 1,
# then the best and the base gains on 8 fresh vehicles each.
#   hsavctl tune tune-pid-gamma.yaml --workers 2
name: tune-pid-gamma
description: Fig. 1 first 30 s, the PID's kp ki kq k_alpha tuned over +-5 % mass and C_L
base: pid-gamma.yaml
overrides:
  - simulation.duration_s=30
  - outputs.recording=false
parameters:
  controller.kp: {low: 0.5, high: 10, log: true}
  controller.ki: {low: 0.05, high: 2, log: true}
  controller.kq: {low: 0.05, high: 2, log: true}
  controller.k_alpha: {low: 0.1, high: 3, log: true}
vehicles:
  per_generation: 4
  seed: 16
  parameters:
    uncertainty.mass: {uniform: [-0.05, 0.05]}
    uncertainty.c_l: {uniform: [-0.05, 0.05]}
objective:
  metrics:
    altitude_tracking_rms_ft: 1.0            # [1/ft]
    elevator_rate_rms_deg_s: 0.1             # [s/deg]
  criteria:
    elevator_max_abs_after_1s_deg: {max: 5}
    velocity_max_abs_error_ft_s: {max: 25}
  failure_penalty: 100
optimizer: {population: 4, generations: 2, sigma0: 0.15, seed: 16}
validation: {vehicles: 8, seed: 161, require_pass_rate: 0.5}
