# Paper Fig. 1 (a 2000 ft altitude step at Mach 15, 110,000 ft) flown by a dynamic-inversion law written outside
# hsavctl: ndi_gamma.py beside this file (docs/your-own-controller.md).
name: ndi-gamma
description: 2000 ft altitude step at Mach 15, 110,000 ft, flown by a dynamic inversion on the flight-path angle
vehicle: winged-cone
initial: {altitude_ft: 110000, velocity_ft_s: 15060, flight_path_angle_deg: 0}
commands:
  filter: {natural_frequency_rad_s: 0.4, damping: 0.9}
  altitude: [{time_s: 0, step_ft: 2000}]
controller:
  kind: ./ndi_gamma.py:NdiGamma
  k_h: 0.2
simulation: {duration_s: 60, output_rate_hz: 100}
