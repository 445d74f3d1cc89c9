"""hsavctl's ``linear`` law (LQR with integral action, control/linear_law.py) written again as a
law of one's own (hsavctl/law.py), for benchmarks/law_overhead.py: the same gain, designed by the
same function, and the same arithmetic, so that the two differ only in how the core reaches them."""

from pydantic import Field

from hsavctl.law import H, H_D, V, V_D, Law, LawParameters, State


class LinearCopyParameters(LawParameters):
    velocity_error_scale_ft_s: float = Field(5.0, gt=0, description="Scale of the velocity error integrated [ft/s]")


class LinearCopy(Law):
    description = "the linear kind's LQR, as a law of one's own"
    Parameters = LinearCopyParameters
    states = (
        State("copy_altitude_error_integral_ft_s", "ft*s", "integral of h_d - h", typical=1.0),
        State("copy_velocity_error_integral_s", "s", "integral of the scaled velocity error", typical=1e-2),
    )

    @staticmethod
    def design(params, point):
        import numpy as np

        from hsavctl.config.controllers import LinearController
        from hsavctl.control.linear import lqr_gain
        from hsavctl.vehicle.trim import trim

        t = point.trim
        tr = trim(point.model, t.altitude_ft, t.velocity_ft_s, t.flight_path_angle_rad)
        gain = lqr_gain(LinearController(velocity_error_scale_ft_s=params.velocity_error_scale_ft_s), point.model, tr)
        return {"gain": gain.ravel(), "x_trim": np.array([t.velocity_ft_s, t.flight_path_angle_rad, t.altitude_ft,
                                                          t.angle_of_attack_rad, 0.0, t.throttle, 0.0])}

    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
        dz[0] = ref[H_D] - x[H]
        dz[1] = (ref[V_D] - x[V]) / k.velocity_error_scale_ft_s
        de = trim.elevator_rad
        bc = trim.throttle
        for i in range(7):
            if i == H:
                dx = x[H] - ref[H_D]
            elif i == V:
                dx = x[V] - ref[V_D]
            else:
                dx = x[i] - k.x_trim[i]
            de -= k.gain[i] * dx
            bc -= k.gain[9 + i] * dx
        de -= k.gain[7] * (-z[0]) + k.gain[8] * (-z[1])
        bc -= k.gain[16] * (-z[0]) + k.gain[17] * (-z[1])
        return de, bc
