# Paper Fig. 2: a 100 ft/s velocity step from trimmed cruise at Mach 15, 110,000 ft.
name: fig2-velocity-step
description: 100 ft/s velocity step at Mach 15, 110,000 ft (paper Fig. 2)
vehicle: winged-cone
initial: {altitude_ft: 110000, velocity_ft_s: 15060, flight_path_angle_deg: 0}
commands:
  filter: {natural_frequency_rad_s: 0.4, damping: 0.9}
  altitude: []
  velocity: [{time_s: 0, step_ft_s: 100}]
controller:
  kind: dsc-nn
  altitude: {k1: 10, k2: 3, k3: 2, tau2_s: 0.005, tau3_s: 0.005, k_h: 0.15}
  velocity: {kp: 0.6, ki: 0.8, error_scale_ft_s: 5, trim_feedforward: true}
simulation: {duration_s: 60, output_rate_hz: 100}
