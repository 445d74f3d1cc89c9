# NASA Langley generic hypersonic vehicle ("winged-cone"), longitudinal model.
# Source: Wang & Stengel, JGCD 23(4), 2000; Xu, Mirmirani & Ioannou, JGCD 27(5), 2004;
# as written out in shared/reference/model-and-controller.md, sections 1 and 3.
# Units: ft, slug, s, rad. Coefficient lists are polynomial coefficients in ascending powers,
# [c0, c1, c2] meaning c0 + c1 x + c2 x^2.
name: winged-cone
description: NASA Langley winged-cone, Mach 15 coefficient fits
mass_slug: 9375.0                 # m
pitch_inertia_slug_ft2: 7.0e6     # I_yy
reference_area_ft2: 3603.0        # S
mean_chord_ft: 80.0               # cbar
earth_radius_ft: 20903500.0       # R_E
gravitational_parameter_ft3_s2: 1.39e16   # mu
atmosphere:
  sea_level_density_slug_ft3: 0.00238     # rho = rho0 exp(-h / H)
  scale_height_ft: 24000.0
  speed_of_sound_ft_s: [996.0, -9.16e-4, 8.99e-9]   # a(h), polynomial in h [ft]
engine:
  damping: 0.7                     # zeta
  natural_frequency_rad_s: 5.0     # omega_n
aerodynamics:
  lift_alpha: [0.0, 0.6203]                         # C_L(alpha)
  drag_alpha: [0.003772, 0.0043378, 0.6450]         # C_D(alpha)
  thrust_below_one: [0.0, 0.02576]                  # C_T(beta), beta < 1
  thrust_above_one: [0.0224, 0.00336]               # C_T(beta), beta >= 1
  moment_alpha: [5.3261e-6, 0.036617, -0.035]       # C_M(alpha)
  moment_pitch_rate: [-0.2289, 0.3015, -6.796]      # C_M(q) = cbar/(2V) q * poly(alpha)
  elevator_effectiveness: 0.0292                    # c_e in C_M(delta_e) = c_e (delta_e - alpha)
