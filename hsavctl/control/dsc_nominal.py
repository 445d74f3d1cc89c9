"""Kind dsc-nominal: the DSC of control/dsc_nn.py with the nominal model's f1/g1, 1/g1, f3/g3 and
1/g3 at the measured state in place of the four networks, and no adaptation: what the networks
add. It flies dsc-nn's body with ``networks`` 0 (control/dsc_nn.py ``dsc_elevator``)."""

from __future__ import annotations

from hsavctl.config.controllers import DscNominalController
from hsavctl.control.common import SURFACE_SIGNALS, TERM_SIGNALS, loop_numbers
from hsavctl.control.dsc_nn import FILTER_STATES, DscNn, dsc_control, filter_start, network_numbers
from hsavctl.law import Law


class DscNominal(Law):
    description = "the same DSC with the nominal model's f1, g1, f3, g3 in place of the networks"
    Parameters = DscNominalController
    states = FILTER_STATES
    signals = (*SURFACE_SIGNALS, *TERM_SIGNALS)
    control = staticmethod(dsc_control)
    stiff_rates = staticmethod(DscNn.stiff_rates)

    @staticmethod
    def design(params, point):
        return {**loop_numbers(params, point), **filter_start(point), **network_numbers(None, point)}
