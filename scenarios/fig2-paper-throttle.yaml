# Paper Fig. 2 with the velocity error in ft/s (error_scale_ft_s: 1), the unit under which the
# paper's throttle reaches about 2.5: here it peaks at 2.35, but the PI then rides the lower
# throttle limit in a limit cycle (43 s saturated, 3.8 ft/s final error). hsavctl's default,
# scenarios/fig2-velocity-step.yaml, takes the error in units of 5 ft/s (throttle peak 0.61, never
# saturated). docs/differences-from-the-paper.md says why.
name: fig2-paper-throttle
description: 100 ft/s velocity step, PI error in ft/s as the paper's throttle suggests (paper Fig. 2)
vehicle: winged-cone
initial: {altitude_ft: 110000, velocity_ft_s: 15060, flight_path_angle_deg: 0}
commands:
  filter: {natural_frequency_rad_s: 0.4, damping: 0.9}
  altitude: []
  velocity: [{time_s: 0, step_ft_s: 100}]
controller:
  kind: dsc-nn
  altitude: {k1: 10, k2: 3, k3: 2, tau2_s: 0.005, tau3_s: 0.005, k_h: 0.15}
  velocity: {kp: 0.6, ki: 0.8, error_scale_ft_s: 1, trim_feedforward: true}
simulation: {duration_s: 60, output_rate_hz: 100}
