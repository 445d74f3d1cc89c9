# CI smoke sweep: 8 short Fig. 1 runs with +-5 % mass and lift errors. Gates CI by its pass rate:
#   hsavctl sweep scenarios/sweeps/ci-smoke.yaml --out results/ci --workers 2
# exits 0 when at least require_pass_rate of the runs pass the criteria, 1 when not, 2 on bad input.
name: ci-smoke
description: Fig. 1 altitude step, first 15 s, +-5 % mass and C_L (Monte Carlo)
base: ../fig1-altitude-step.yaml
method: monte-carlo
samples: 8
seed: 20101
overrides:                       # applied to every run before the parameters
  - simulation.duration_s=15
  - outputs.recording=false      # no recording.rrd: CI keeps only the time series and summaries
outputs:
  timeseries: all                # 8 short runs: keep every time series (docs/api.md queries them)
parameters:
  uncertainty.mass: {uniform: [-0.05, 0.05]}
  uncertainty.c_l: {uniform: [-0.05, 0.05]}
criteria:                        # after 15 s the 2000 ft step is well under way, not settled
  altitude_final_error_ft: {max: 1000}
  elevator_max_abs_after_1s_deg: {max: 10}   # a plant error saturates the elevator for a few ms at t = 0
  flight_path_angle_max_abs_deg: {max: 2}
  velocity_max_abs_error_ft_s: {max: 5}
require_pass_rate: 1.0
