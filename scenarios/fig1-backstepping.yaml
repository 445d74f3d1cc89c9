# The Fig. 1 command (2000 ft altitude step) flown by the backstepping baseline: the DSC's three
# steps without the filters, the virtual controls differentiated analytically.
name: fig1-backstepping
description: 2000 ft altitude step at Mach 15, 110,000 ft, controller backstepping
initial: {altitude_ft: 110000, velocity_ft_s: 15060}
commands:
  altitude: [{time_s: 0, step_ft: 2000}]
controller: {kind: backstepping}
simulation: {duration_s: 60, output_rate_hz: 100}
