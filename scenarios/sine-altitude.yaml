# A sinusoidal altitude command, 100 sin(0.3 t) ft about the Mach 15, 110,000 ft trim.
name: sine-altitude
description: 100 sin(0.3 t) ft altitude command at Mach 15, 110,000 ft
initial: {altitude_ft: 110000, velocity_ft_s: 15060}
commands:
  altitude_profile:
    sinusoids: [{time_s: 0, amplitude: 100, frequency_rad_s: 0.3}]
simulation: {duration_s: 60, output_rate_hz: 100}
