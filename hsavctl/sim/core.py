"""The compiled simulation core, by concern: the closed-loop right-hand side (:mod:`.rhs`), the
Butcher tableaux (:mod:`.tableaux`), the integrators (:mod:`.integrators`, the additive ones in
:mod:`.imex`) and the output recorder (:mod:`.recorder`). This module gathers their public names in one place
(docs/architecture.md)."""

from hsavctl.sim import integrators as _explicit
from hsavctl.sim.imex import simulate_imex, stiff_rates  # noqa: F401
from hsavctl.sim.integrators import E_ALPHA_MAX, E_H_MAX, E_H_MIN, E_V_MAX, E_V_MIN, N_ENVELOPE  # noqa: F401
from hsavctl.sim.recorder import (  # noqa: F401
    COL_AUX,
    COL_MACH,
    COL_STATE,
    COL_TIME,
    COL_TRUE,
    N_COLS,
    OUT_AUX,
    OUT_STATE,
    ROW_BLOCK,
)
from hsavctl.sim.rhs import (  # noqa: F401
    MEAS_STATE,
    N_INPUT,
    U_ELEV_DELTA,
    U_H_CMD,
    U_NOISE_IDX,
    U_THR_DELTA,
    U_V_CMD,
    closed_loop_rhs,
    command_filter,
    profile_value,
    rhs_of,
    variant,
)
from hsavctl.sim.tableaux import (  # noqa: F401
    _DOPRI5,
    _RK54_TABLEAUX,
    _TSIT5,
    _TSIT5_DENSE,
    ADDITIVE,
    ARK324,
    ARK436,
    BS3,
    DOPRI5,
    INTEGRATOR_ARK324,
    INTEGRATOR_ARK436,
    INTEGRATOR_BS3,
    INTEGRATOR_DOPRI5,
    INTEGRATOR_RK4,
    INTEGRATOR_TSIT5,
    TSIT5,
    AdditiveTableau,
    Tableau,
)


def simulate(law, settings, arrays, out, stop):
    """Integrate the closed loop (sim/integrators.py ``simulate``): the explicit integrators there,
    the additive (IMEX) ones of sim/imex.py."""
    if settings.integrator in ADDITIVE:
        return simulate_imex(law, settings, arrays, out, stop)
    return _explicit.simulate(law, settings, arrays, out, stop)
