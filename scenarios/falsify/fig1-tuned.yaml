# The tuned dsc-nn gains of scenarios/fig1-tuned.yaml over the robustness study's box
# (scenarios/sweeps/robustness-fig1-tuned.yaml: +-10 % on mass, pitch inertia and the lift, drag,
# pitching-moment and elevator coefficients, +-15 % on the air density), searched for the vehicle
# of smallest margin against the Fig. 1 requirements; 200 random vehicles of that box all passed.
#   hsavctl falsify scenarios/falsify/fig1-tuned.yaml --workers 2
# Results: docs/falsification.md.
name: fig1-tuned-falsify
description: tuned dsc-nn gains (fig1-tuned.yaml) on the worst vehicle of the robustness study's box
base: ../fig1-tuned.yaml
overrides:
  - outputs.recording=false
search:
  uncertainty.mass: {low: -0.1, high: 0.1}
  uncertainty.pitch_inertia: {low: -0.1, high: 0.1}
  uncertainty.c_l: {low: -0.1, high: 0.1}
  uncertainty.c_d: {low: -0.1, high: 0.1}
  uncertainty.c_m_alpha: {low: -0.1, high: 0.1}
  uncertainty.c_e: {low: -0.1, high: 0.1}
  uncertainty.density: {low: -0.15, high: 0.15}
criteria:                                   # the Fig. 1 requirements, as in the robustness study
  altitude_final_error_ft: {max: 20}
  altitude_overshoot_pct: {max: 5}
  elevator_max_abs_after_1s_deg: {max: 5}
  velocity_max_abs_error_ft_s: {max: 25}
optimizer: {restarts: bipop, budget: 200, sigma0: 0.3, seed: 2025}
baseline: {enabled: true, seed: 2000}
