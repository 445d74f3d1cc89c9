# Paper Fig. 1 (a 2000 ft altitude step from trimmed cruise at Mach 15, 110,000 ft) behind a real
# elevator: a second-order servo of 50 rad/s and damping 0.7, +-20 deg and 60 deg/s, the limits
# applied inside the actuator (docs/actuators-and-saturation.md). Flown by dsc-nn-cf, the DSC with
# command-filtered saturation compensation; the paper's dsc-nn diverges behind this servo:
#   hsavctl run scenarios/fig1-rate-limited.yaml --set controller.kind=dsc-nn --set name=fig1-rate-limited-dsc-nn
name: fig1-rate-limited
description: 2000 ft altitude step at Mach 15, 110,000 ft behind a 50 rad/s, 60 deg/s elevator, controller dsc-nn-cf
vehicle: winged-cone
initial: {altitude_ft: 110000, velocity_ft_s: 15060, flight_path_angle_deg: 0}
commands:
  filter: {natural_frequency_rad_s: 0.4, damping: 0.9}
  altitude: [{time_s: 0, step_ft: 2000}]
  velocity: []
controller: {kind: dsc-nn-cf}  # the paper's gains, and the compensation's defaults (docs/actuators-and-saturation.md)
actuators:
  elevator_model: second-order
  elevator_natural_frequency_rad_s: 50
  elevator_damping: 0.7
  elevator_min_deg: -20
  elevator_max_deg: 20
  elevator_rate_max_deg_s: 60
simulation: {duration_s: 60, output_rate_hz: 100}
