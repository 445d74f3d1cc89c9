"""The packed vehicle parameter vector p, declared once: each entry's name, unit, description and
where its value comes from in the vehicle file (with the uncertainty factor that scales it). From
it come the index constants (vehicle/layout_constants.py, generated) and the packing
(vehicle/params.py ``pack``); vehicle/model.py reads p."""

from __future__ import annotations

from hsavctl.declare import Entry


def _v(path: str, factor: str | None = None, k: int | None = None):
    """A vehicle parameter's fill: the vehicle file's value at ``path`` (element ``k`` of a list),
    times (1 + delta) of the uncertainty ``factor`` when there is one."""
    def fill(x):
        value = x.vehicle
        for part in path.split("."):
            value = getattr(value, part)
        if k is not None:
            value = value[k]
        return value * x.factors[factor] if factor else value
    return fill


# The packed vehicle parameters p (vehicle/params.py pack; read by vehicle/model.py): the simulated
# plant, with the uncertainty applied, and the controller's nominal model (the C_NOMINAL block of
# c, without it). ``x`` is (vehicle, factors).
VEHICLE = (
    Entry("MASS", "slug", "mass m", fill=_v("mass_slug", "mass")),
    Entry("IYY", "slug*ft^2", "pitch moment of inertia I_yy", fill=_v("pitch_inertia_slug_ft2", "pitch_inertia")),
    Entry("AREA", "ft^2", "reference area S", fill=_v("reference_area_ft2")),
    Entry("CHORD", "ft", "mean aerodynamic chord cbar", fill=_v("mean_chord_ft")),
    Entry("R_EARTH", "ft", "radius of the Earth R_E", fill=_v("earth_radius_ft")),
    Entry("MU", "ft^3/s^2", "gravitational parameter mu", fill=_v("gravitational_parameter_ft3_s2")),
    Entry("RHO0", "slug/ft^3", "sea-level density", fill=_v("atmosphere.sea_level_density_slug_ft3", "density")),
    Entry("SCALE_HEIGHT", "ft", "density scale height", fill=_v("atmosphere.scale_height_ft")),
    # C_L = CL0 + CL1 alpha
    *(Entry(f"CL{k}", "1", f"lift coefficient, alpha^{k} term", fill=_v("aerodynamics.lift_alpha", "c_l", k))
      for k in range(2)),
    # C_D = CD0 + CD1 alpha + CD2 alpha^2
    *(Entry(f"CD{k}", "1", f"drag coefficient, alpha^{k} term", fill=_v("aerodynamics.drag_alpha", "c_d", k))
      for k in range(3)),
    # C_T = CT_LO0 + CT_LO1 beta for beta < 1, CT_HI0 + CT_HI1 beta for beta >= 1
    *(Entry(f"CT_LO{k}", "1", f"thrust coefficient below beta = 1, beta^{k} term",
            fill=_v("aerodynamics.thrust_below_one", "c_t", k)) for k in range(2)),
    *(Entry(f"CT_HI{k}", "1", f"thrust coefficient from beta = 1, beta^{k} term",
            fill=_v("aerodynamics.thrust_above_one", "c_t", k)) for k in range(2)),
    # C_M(alpha) = CMA0 + CMA1 alpha + CMA2 alpha^2
    *(Entry(f"CMA{k}", "1", f"pitching moment, alpha^{k} term", fill=_v("aerodynamics.moment_alpha", "c_m_alpha", k))
      for k in range(3)),
    # C_M(q) = cbar / (2 V) q (CMQ0 + CMQ1 alpha + CMQ2 alpha^2)
    *(Entry(f"CMQ{k}", "1", f"pitch-damping moment, alpha^{k} term",
            fill=_v("aerodynamics.moment_pitch_rate", "c_m_q", k)) for k in range(3)),
    # C_M(delta_e) = CE (delta_e - alpha)
    Entry("CE", "1", "elevator effectiveness c_e", fill=_v("aerodynamics.elevator_effectiveness", "c_e")),
    Entry("ENGINE_ZETA", "1", "engine damping", fill=_v("engine.damping")),
    Entry("ENGINE_WN", "rad/s", "engine natural frequency", fill=_v("engine.natural_frequency_rad_s")),
    # a(h) = SOS0 + SOS1 h + SOS2 h^2
    *(Entry(f"SOS{k}", "ft/s" if k == 0 else f"ft^{1 - k}/s", f"speed of sound, h^{k} term",
            fill=_v("atmosphere.speed_of_sound_ft_s", None, k)) for k in range(3)),
)
