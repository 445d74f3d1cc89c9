# The Fig. 1 command (2000 ft altitude step) flown by the dsc-nominal controller, for comparison.
name: fig1-dsc-nominal
description: 2000 ft altitude step at Mach 15, 110,000 ft, controller dsc-nominal
initial: {altitude_ft: 110000, velocity_ft_s: 15060}
commands:
  altitude: [{time_s: 0, step_ft: 2000}]
controller: {kind: dsc-nominal}
simulation: {duration_s: 60, output_rate_hz: 100}
