"""Open loop: the trim elevator and throttle plus the scheduled changes (kind open-loop), a law of
hsavctl/law.py. It flies the simulated vehicle's own trim, so that a perturbed vehicle starts in
equilibrium (hsavctl/law.py DesignPoint.plant_trim)."""

from __future__ import annotations

import math

from hsavctl.config.controllers import OpenLoopController
from hsavctl.control.references import ELEV_DELTA, THR_DELTA
from hsavctl.law import Law, Schedule


def open_loop_control(t, x, ref, trim, k, z, dz, out, model):
    """(elevator, throttle): the plant's trim plus the schedule's current changes."""
    return k.elevator_trim_rad + ref[ELEV_DELTA], k.throttle_trim + ref[THR_DELTA]


class OpenLoop(Law):
    description = "trim elevator and throttle plus scheduled changes"
    Parameters = OpenLoopController
    control = staticmethod(open_loop_control)

    @staticmethod
    def design(params, point):
        return {"elevator_trim_rad": point.plant_trim.elevator_rad, "throttle_trim": point.plant_trim.throttle}

    @staticmethod
    def schedule(params):
        return Schedule(elevator_times_s=tuple(e.time_s for e in params.elevator),
                        elevator_delta_rad=tuple(math.radians(e.delta_deg) for e in params.elevator),
                        throttle_times_s=tuple(e.time_s for e in params.throttle),
                        throttle_delta=tuple(e.delta for e in params.throttle))
