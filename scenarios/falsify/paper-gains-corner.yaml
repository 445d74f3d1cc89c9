# A case with a small, known failure region: the paper's gains on the first 15 s of the Fig. 1 step
# over +-5 % mass and C_L errors (the CI smoke box) pass the elevator requirement of the smoke
# sweep (at most 10 deg after the first second) everywhere but in one corner, lighter and with
# more lift (mass below about -4.6 %, C_L above about +4.6 %), where the elevator runs into its
# 20 deg limit. The search against uniform sampling over seeds 1-5:
#   python benchmarks/falsify_seeds.py scenarios/falsify/paper-gains-corner.yaml --seeds 1 2 3 4 5
# Results: docs/falsification.md.
name: paper-gains-corner
description: paper gains, Fig. 1 first 15 s, +-5 % mass and C_L, elevator within 10 deg after 1 s
base: ../fig1-altitude-step.yaml
overrides:
  - simulation.duration_s=15
  - outputs.recording=false
search:
  uncertainty.mass: {low: -0.05, high: 0.05}
  uncertainty.c_l: {low: -0.05, high: 0.05}
criteria:
  elevator_max_abs_after_1s_deg: {max: 10}
optimizer: {restarts: bipop, budget: 60, population: 6, sigma0: 0.3, seed: 1}
