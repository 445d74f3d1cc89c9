# Robustness of the Fig. 1 altitude step: 500 plant draws crossed with three values of the first
# surface gain (1500 runs). Every grid value sees the same 500 draws (common random numbers).
#   hsavctl sweep scenarios/sweeps/fig1-monte-carlo.yaml --no-recording
#   hsavctl summarize results/fig1-monte-carlo
name: fig1-monte-carlo
description: Fig. 1 with mass and lift errors, k1 in {5, 10, 20}
base: ../fig1-altitude-step.yaml          # a scenario; paths relative to this file
method: monte-carlo                        # grid | random | latin-hypercube | sobol | monte-carlo
samples: 500                               # for the sampled methods
seed: 20101
parameters:                                # dotted scenario paths, as for --set
  controller.altitude.k1: {values: [5, 10, 20]}        # a grid axis (crossed with the samples)
  uncertainty.mass: {uniform: [-0.1, 0.1]}
  uncertainty.c_l: {normal: {mean: 0.0, std: 0.05}}
criteria:                                  # what counts as a pass for one run
  altitude_settling_time_s: {max: 40}      # null (never settled within 60 s) fails
  # elevator_max_abs_deg would count the first instants, where any plant error saturates the
  # elevator (20 deg) for a few milliseconds; judge the response after the first second instead
  elevator_max_abs_after_1s_deg: {max: 10}
require_pass_rate: 0.95                    # the sweep's exit code depends on it
