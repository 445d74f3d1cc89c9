# CI smoke falsification: the first 15 s of the Fig. 1 step with the paper's gains, searched over
# +-4 % mass and C_L errors by CMA-ES (30 runs), against 30 uniform samples of the same box, with
# the smoke sweep's criteria. The paper's gains pass in this box (they fail near the corners of the
# +-5 % box, scenarios/falsify/paper-gains-corner.yaml), so a failing vehicle found here is news.
#   hsavctl falsify scenarios/falsify/ci-smoke.yaml --out results/ci-falsify --workers 2
# exits 0 when no run of the box fails the criteria, 1 when a failing vehicle is found, 2 on bad input.
name: ci-smoke-falsify
description: Fig. 1 first 15 s, paper gains, +-4 % mass and C_L searched for a failing vehicle
base: ../fig1-altitude-step.yaml
overrides:
  - simulation.duration_s=15
  - outputs.recording=false
search:
  uncertainty.mass: {low: -0.04, high: 0.04}
  uncertainty.c_l: {low: -0.04, high: 0.04}
criteria:                                    # as the smoke sweep: the step is under way, not settled
  altitude_final_error_ft: {max: 1000}
  elevator_max_abs_after_1s_deg: {max: 10}
  flight_path_angle_max_abs_deg: {max: 2}
  velocity_max_abs_error_ft_s: {max: 5}
optimizer: {restarts: bipop, budget: 30, population: 6, sigma0: 0.3, seed: 25}
baseline: {enabled: true, seed: 251}
