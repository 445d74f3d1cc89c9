# Paper Fig. 1 (a 2000 ft altitude step at Mach 15, 110,000 ft) flown by a PID law written outside
# hsavctl: pid_gamma.py beside this file (docs/your-own-controller.md).
name: pid-gamma
description: 2000 ft altitude step at Mach 15, 110,000 ft, flown by a PID on the flight-path angle
vehicle: winged-cone
initial: {altitude_ft: 110000, velocity_ft_s: 15060, flight_path_angle_deg: 0}
commands:
  filter: {natural_frequency_rad_s: 0.4, damping: 0.9}
  altitude: [{time_s: 0, step_ft: 2000}]
controller:
  kind: ./pid_gamma.py:PidGamma
  k_h: 0.2
  kp: 3.0
  ki: 0.4
  kq: 0.2
  k_alpha: 0.5
simulation: {duration_s: 60, output_rate_hz: 100}
