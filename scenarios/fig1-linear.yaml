# The Fig. 1 command (2000 ft altitude step) flown by the linear controller, for comparison.
name: fig1-linear
description: 2000 ft altitude step at Mach 15, 110,000 ft, controller linear
initial: {altitude_ft: 110000, velocity_ft_s: 15060}
commands:
  altitude: [{time_s: 0, step_ft: 2000}]
controller: {kind: linear}
simulation: {duration_s: 60, output_rate_hz: 100}
