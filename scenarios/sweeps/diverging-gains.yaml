# A grid that reaches past the stable region: large errors of the pitch stiffness C_M(alpha) make
# the angle of attack leave its envelope within seconds. The diverged runs are recorded with their
# reason (summary.parquet 'status' and 'reason') and the sweep goes on; with require_pass_rate
# 0.5 the exit code says whether at least half of the grid holds.
name: diverging-gains
description: Fig. 1 over a grid of C_M(alpha) errors and k3 gains, some of which diverge
base: ../fig1-altitude-step.yaml
method: grid
overrides:
  - simulation.duration_s=20
  - outputs.recording=false
parameters:
  uncertainty.c_m_alpha: {values: [0.0, 1.0, 2.0, 5.0]}
  controller.altitude.k3: {values: [1, 2, 4]}
criteria:
  elevator_max_abs_deg: {max: 20}
require_pass_rate: 0.5
