"""The peer: hsavctl's closed loop written plainly, as a researcher would, with numpy and
``scipy.integrate.solve_ivp``.

The right-hand side below is written from the paper's equations as docs/vehicle-model.md gives them (and the
controller's, docs/design-choices.md) and does not call any of hsavctl's compiled functions. What it takes from hsavctl is design data
only, from :func:`hsavctl.sim.driver.build_problem`: the trim (from which the peer builds its
own initial state), the network centres, initial weights and input scaling, and the throttle
feed-forward (the nominal model's trim throttle). The peer's state layout is its own.
The plant constants come from the vehicle file (with the scenario's uncertainty applied here) and
the gains from the scenario.

Integration: ``solve_ivp(method="RK45")`` (Dormand-Prince 5(4), scipy's own step control) with
``rtol`` and, unless given, a per-state ``atol = rtol x typical size``: 1 for the states in ft or
ft/s (V, h, the command-filter states), 1e-2 for everything else (angles, rates, throttle, DSC
filters, integral, weights) -- the same sizes hsavctl uses, so both integrators are asked for the
same accuracy. Outputs come from ``t_eval`` (scipy's dense output) on the scenario's output grid.

Commands are piecewise constant: the integration is split at every event time, so no step
straddles a discontinuity. A row at an event time t_k > 0 reports the algebraic signals (elevator,
throttle command, ...) with the command in force just before t_k (the left limit), as hsavctl does;
the row at t = 0 uses the command at t = 0.

    from benchmarks.peers.scipy_peer import run_peer
    cols = run_peer(scenario, vehicle, rtol=1e-8)
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

# State layout of the peer (its own; the start is built from hsavctl's trim and initial weights).
IV, IGAMMA, IH, IALPHA, IQ, IBETA, IBETA_DOT = range(7)  # plant, the paper's vehicle model
IHD, IHD1, IHD2 = 7, 8, 9  # altitude command filter: h_d, h_d', h_d''
IVD, IVD1, IVD2 = 10, 11, 12  # velocity command filter
IZ2, IZ3 = 13, 14  # DSC first-order filters (paper eqs. 20, 24)
IVINT = 15  # integral of the scaled velocity error
IW = 16  # weights W_gf1 | W_g1 | W_gf3 | W_g3 follow

NAMES = ("gf1", "g1", "gf3", "g3")


def typical_sizes(n: int) -> np.ndarray:
    """Typical size of each state: 1 for ft and ft/s states, 1e-2 for the rest (see module doc)."""
    sz = np.full(n, 1e-2)
    sz[[IV, IH, IHD, IHD1, IHD2, IVD, IVD1, IVD2]] = 1.0
    return sz


class _Plant:
    """The winged-cone constants (the paper's vehicle model), uncertainty applied as factors (1 + delta)."""

    def __init__(self, vehicle, unc):
        a = vehicle.aerodynamics
        self.m = vehicle.mass_slug * (1 + unc.mass)  # [slug]
        self.iyy = vehicle.pitch_inertia_slug_ft2 * (1 + unc.pitch_inertia)  # [slug ft^2]
        self.S = vehicle.reference_area_ft2  # [ft^2]
        self.cbar = vehicle.mean_chord_ft  # [ft]
        self.RE = vehicle.earth_radius_ft  # [ft]
        self.mu = vehicle.gravitational_parameter_ft3_s2  # [ft^3/s^2]
        self.rho0 = vehicle.atmosphere.sea_level_density_slug_ft3 * (1 + unc.density)
        self.hs = vehicle.atmosphere.scale_height_ft
        self.cl = np.array(a.lift_alpha) * (1 + unc.c_l)
        self.cd = np.array(a.drag_alpha) * (1 + unc.c_d)
        self.ct_lo = np.array(a.thrust_below_one) * (1 + unc.c_t)
        self.ct_hi = np.array(a.thrust_above_one) * (1 + unc.c_t)
        self.cma = np.array(a.moment_alpha) * (1 + unc.c_m_alpha)
        self.cmq = np.array(a.moment_pitch_rate) * (1 + unc.c_m_q)
        self.ce = a.elevator_effectiveness * (1 + unc.c_e)
        self.zeta = vehicle.engine.damping
        self.wn = vehicle.engine.natural_frequency_rad_s

    def derivatives(self, V, gamma, h, alpha, q, beta, beta_dot, delta_e, beta_c):
        """(Vdot, gammadot, hdot, alphadot, qdot, betadot, betaddot), the paper's vehicle model."""
        r = h + self.RE
        rho = self.rho0 * math.exp(-h / self.hs)
        qbar = 0.5 * rho * V * V
        C_L = self.cl[0] + self.cl[1] * alpha
        C_D = self.cd[0] + self.cd[1] * alpha + self.cd[2] * alpha**2
        if beta < 1.0:
            C_T = self.ct_lo[0] + self.ct_lo[1] * beta
        else:
            C_T = self.ct_hi[0] + self.ct_hi[1] * beta
        C_Ma = self.cma[0] + self.cma[1] * alpha + self.cma[2] * alpha**2
        C_Mq = self.cbar / (2 * V) * q * (self.cmq[0] + self.cmq[1] * alpha + self.cmq[2] * alpha**2)
        C_Me = self.ce * (delta_e - alpha)
        L = qbar * self.S * C_L
        D = qbar * self.S * C_D
        T = qbar * self.S * C_T
        Myy = qbar * self.S * self.cbar * (C_Ma + C_Mq + C_Me)
        Vdot = (T * math.cos(alpha) - D) / self.m - self.mu * math.sin(gamma) / r**2
        gammadot = (L + T * math.sin(alpha)) / (self.m * V) - (self.mu - V**2 * r) * math.cos(gamma) / (V * r**2)
        hdot = V * math.sin(gamma)
        alphadot = q - gammadot
        qdot = Myy / self.iyy
        betaddot = -2 * self.zeta * self.wn * beta_dot - self.wn**2 * beta + self.wn**2 * beta_c
        return Vdot, gammadot, hdot, alphadot, qdot, beta_dot, betaddot


class PeerLoop:
    """The closed loop: command filters, guidance, DSC + RBF networks, PI throttle, plant."""

    def __init__(self, scenario, vehicle, prob):
        ctl = scenario.controller
        if getattr(ctl, "kind", None) != "dsc-nn":
            raise ValueError("the peer implements the dsc-nn controller only")
        self.plant = _Plant(vehicle, scenario.uncertainty)
        a, nw, vl = ctl.altitude, ctl.networks, ctl.velocity
        self.k1, self.k2, self.k3 = a.k1, a.k2, a.k3
        self.tau2, self.tau3, self.k_h = a.tau2_s, a.tau3_s, a.k_h
        self.sin_gamma_d_max = math.sin(math.radians(a.max_flight_path_angle_ref_deg))
        self.kp, self.ki, self.e_scale = vl.kp, vl.ki, vl.error_scale_ft_s
        # design data from hsavctl: the feed-forward is the nominal model's trim throttle
        from hsavctl.vehicle.params import pack
        from hsavctl.vehicle.trim import trim
        ini = scenario.initial
        nominal = trim(pack(vehicle), ini.altitude_ft, ini.velocity_ft_s, math.radians(ini.flight_path_angle_deg))
        self.beta_ff = nominal.throttle if vl.trim_feedforward else 0.0
        act = scenario.actuators
        self.de_min, self.de_max = math.radians(act.elevator_min_deg), math.radians(act.elevator_max_deg)
        self.bc_min, self.bc_max = act.throttle_min, act.throttle_max
        f = scenario.commands.filter
        self.fwn, self.fzeta = f.natural_frequency_rad_s, f.damping
        k = prob.law.k  # hsavctl's design of its networks (control/dsc_nn.py network_numbers)
        self.centre = np.array([k.x1_centre, k.x2_centre, k.x3_centre])  # input scaling: s = (x - centre) / half
        self.half = np.array([k.x1_half, k.x2_half, k.x3_half])
        self.C = {n: np.asarray(getattr(k, f"c_{n}").T, float) for n in NAMES}  # (N, d)
        lay, start = prob.states, prob.law.sizes.law_y  # the initial weights: the law's blocks of y0
        names = [st.name for st in lay.states]
        self.w0 = {}
        for n in NAMES:
            at = names.index(f"{n}_weight")
            self.w0[n] = prob.y0[start + lay.offsets[at]:start + lay.offsets[at] + lay.sizes[at]].copy()
        self.inv_eta2 = {n: 1.0 / getattr(nw, n).width ** 2 for n in NAMES}
        self.Gamma = {n: getattr(nw, n).gain for n in NAMES}
        self.sigma = {n: getattr(nw, n).sigma for n in NAMES}
        self.slices = {}
        o = IW
        for n in NAMES:
            self.slices[n] = slice(o, o + len(self.C[n]))
            o += len(self.C[n])
        self.n_state = o
        self.h_trim = prob.trim.altitude_ft
        self.v_trim = prob.trim.velocity_ft_s

    def initial_state(self, prob) -> np.ndarray:
        """The start: trimmed plant, filters at the trim command, z2(0) = x2(0), z3(0) = x3(0) = 0
        (paper eqs. 20, 24), zero velocity-error integral, hsavctl's initial weights."""
        tr = prob.trim
        y = np.zeros(self.n_state)
        y[IV], y[IGAMMA], y[IH] = tr.velocity_ft_s, tr.flight_path_angle_rad, tr.altitude_ft
        y[IALPHA], y[IBETA] = tr.alpha_rad, tr.throttle
        y[IHD], y[IVD] = tr.altitude_ft, tr.velocity_ft_s
        y[IZ2] = tr.flight_path_angle_rad + tr.alpha_rad
        for n in NAMES:
            y[self.slices[n]] = self.w0[n]
        return y

    def _xi(self, name, s):
        """Gaussian basis xi_j = exp(-|s - c_j|^2 / eta^2) over all nodes (paper eq. 9)."""
        C = self.C[name]
        d2 = ((s[: C.shape[1]] - C) ** 2).sum(axis=1)
        return np.exp(-d2 * self.inv_eta2[name])

    def _filter(self, x, x1, x2, u):
        """Third-order command filter wn^3 / ((s + wn)(s^2 + 2 zeta wn s + wn^2)):
        x''' = wn^3 (u - x) - (wn^2 + 2 zeta wn^2) x' - (wn + 2 zeta wn) x''."""
        wn, z = self.fwn, self.fzeta
        return wn**3 * (u - x) - (wn**2 + 2 * z * wn**2) * x1 - (wn + 2 * z * wn) * x2

    def references(self, y, dy, h_cmd, v_cmd):
        """The command filters' derivatives (written into dy) and the guidance (gamma_d, gamma_d')."""
        V, gamma, h = y[IV], y[IGAMMA], y[IH]
        # command filters
        dy[IHD], dy[IHD1] = y[IHD1], y[IHD2]
        dy[IHD2] = self._filter(y[IHD], y[IHD1], y[IHD2], h_cmd)
        dy[IVD], dy[IVD1] = y[IVD1], y[IVD2]
        dy[IVD2] = self._filter(y[IVD], y[IVD1], y[IVD2], v_cmd)

        # guidance, paper eq. 7: gamma_d = asin(k_h (h_d - h) / V); its derivative from
        # h_d' and hdot = V sin(gamma), V' neglected (docs/design-choices.md); clamped like hsavctl
        arg = self.k_h * (y[IHD] - h) / V
        darg = self.k_h * (y[IHD1] - V * math.sin(gamma)) / V
        if abs(arg) > self.sin_gamma_d_max:
            arg = math.copysign(self.sin_gamma_d_max, arg)
            darg = 0.0
        return math.asin(arg), darg / math.sqrt(1 - arg * arg)

    def networks(self, y):
        """Strict-feedback states x1, x2, x3 (the paper's strict-feedback form), the weights and the bases at the
        networks' scaled inputs."""
        x1, x2, x3 = y[IGAMMA], y[IGAMMA] + y[IALPHA], y[IQ]
        s = (np.array([x1, x2, x3]) - self.centre) / self.half
        W = {n: y[self.slices[n]] for n in NAMES}
        return x1, x2, x3, W, {n: self._xi(n, s) for n in NAMES}

    def evaluate(self, y, h_cmd, v_cmd):
        """(dy, signals) at state y with the commands h_cmd [ft], v_cmd [ft/s]."""
        dy = np.empty_like(y)
        V, gamma, h, alpha, q = y[IV], y[IGAMMA], y[IH], y[IALPHA], y[IQ]
        yr, yr_dot = self.references(y, dy, h_cmd, v_cmd)

        x1, x2, x3, W, xi = self.networks(y)

        # step 1
        S1 = x1 - yr
        x2_bar = -W["gf1"] @ xi["gf1"] + (W["g1"] @ xi["g1"]) * yr_dot - self.k1 * S1
        z2_dot = (x2_bar - y[IZ2]) / self.tau2
        # step 2
        S2 = x2 - y[IZ2]
        x3_bar = -self.k2 * S2 + z2_dot
        z3_dot = (x3_bar - y[IZ3]) / self.tau3
        # step 3
        S3 = x3 - y[IZ3]
        de_cmd = -W["gf3"] @ xi["gf3"] + (W["g3"] @ xi["g3"]) * z3_dot - self.k3 * S3
        dy[IZ2], dy[IZ3] = z2_dot, z3_dot
        # sigma-modification update laws
        dy[self.slices["gf1"]] = self.Gamma["gf1"] * (S1 * xi["gf1"] - self.sigma["gf1"] * W["gf1"])
        dy[self.slices["g1"]] = self.Gamma["g1"] * (-S1 * xi["g1"] * yr_dot - self.sigma["g1"] * W["g1"])
        dy[self.slices["gf3"]] = self.Gamma["gf3"] * (S3 * xi["gf3"] - self.sigma["gf3"] * W["gf3"])
        dy[self.slices["g3"]] = self.Gamma["g3"] * (-S3 * xi["g3"] * z3_dot - self.sigma["g3"] * W["g3"])

        # PI velocity loop on the scaled error, trim throttle as feed-forward
        e = (y[IVD] - V) / self.e_scale
        dy[IVINT] = e
        bc_cmd = self.beta_ff + self.kp * e + self.ki * y[IVINT]

        de = min(max(de_cmd, self.de_min), self.de_max)
        bc = min(max(bc_cmd, self.bc_min), self.bc_max)
        dy[IV:IBETA_DOT + 1] = self.plant.derivatives(V, gamma, h, alpha, q, y[IBETA], y[IBETA_DOT], de, bc)
        sig = {"elevator_rad": de, "elevator_cmd_rad": de_cmd, "throttle_cmd": bc,
               "flight_path_angle_ref_rad": yr, "flight_path_angle_ref_rate_rad_s": yr_dot,
               "s1_rad": S1, "s2_rad": S2, "s3_rad_s": S3}
        return dy, sig


def _command(events, time_attr, value_attr, t, trim_value):
    v = 0.0
    for e in events:
        if getattr(e, time_attr) <= t + 1e-9:
            v = getattr(e, value_attr)
    return trim_value + v


def run_peer(scenario, vehicle, rtol: float = 1e-6, atol=None, *, prob=None) -> dict[str, np.ndarray]:
    """Simulate ``scenario`` with the peer; returns named columns on the scenario's output grid.

    Args:
        scenario, vehicle: validated hsavctl models (:class:`~hsavctl.config.schema.Scenario`,
            :class:`~hsavctl.vehicle.params.Vehicle`).
        rtol: relative tolerance of solve_ivp.
        atol: absolute tolerance, a scalar or per state; default ``rtol x typical_sizes``.
        prob: a prebuilt :class:`~hsavctl.sim.driver.CoreProblem` (design data); built if None.

    Returns:
        Columns (same names and units as hsavctl's): time_s, altitude_ft, velocity_ft_s,
        flight_path_angle_rad, angle_of_attack_rad, pitch_rate_rad_s, throttle, elevator_rad,
        elevator_cmd_rad, throttle_cmd, altitude_ref_ft, velocity_ref_ft_s, z2_rad, z3_rad_s,
        flight_path_angle_ref_rad, ..., plus ``nfev`` (a 1-element array: right-hand-side
        evaluations) and ``y_final`` (the whole final state).
    """
    if prob is None:
        from hsavctl.sim.driver import build_problem
        prob = build_problem(scenario, vehicle)
    loop = PeerLoop(scenario, vehicle, prob)
    y = loop.initial_state(prob)
    if atol is None:
        atol = rtol * typical_sizes(y.size)
    sim = scenario.simulation
    n_rows = int(round(sim.duration_s * sim.output_rate_hz)) + 1
    t_out = np.arange(n_rows) / sim.output_rate_hz
    cmds = scenario.commands
    events = sorted({e.time_s for e in cmds.altitude} | {e.time_s for e in cmds.velocity})
    cuts = [0.0] + [t for t in events if 1e-9 < t < sim.duration_s - 1e-9] + [float(sim.duration_s)]

    def commands(t):
        return (_command(cmds.altitude, "time_s", "step_ft", t, loop.h_trim),
                _command(cmds.velocity, "time_s", "step_ft_s", t, loop.v_trim))

    Y = np.empty((n_rows, y.size))
    row_cmd = np.empty((n_rows, 2))
    Y[0] = y
    row_cmd[0] = commands(0.0)
    nfev = 0
    for ta, tb in zip(cuts[:-1], cuts[1:]):
        hc, vc = commands(ta)
        sel = np.nonzero((t_out > ta + 1e-9) & (t_out <= tb + 1e-9))[0]
        t_eval = t_out[sel]
        if not (t_eval.size and abs(t_eval[-1] - tb) < 1e-9):
            t_eval = np.append(t_eval, tb)  # the segment's end state is needed for the next one
        sol = solve_ivp(lambda t, yy: loop.evaluate(yy, hc, vc)[0], (ta, tb), y, method="RK45",
                        rtol=rtol, atol=atol, t_eval=t_eval)
        if sol.status != 0:
            raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]}: {sol.message}")
        nfev += sol.nfev
        Y[sel] = sol.y[:, :sel.size].T
        row_cmd[sel] = (hc, vc)
        y = sol.y[:, -1]

    sigs = [loop.evaluate(Y[i], *row_cmd[i])[1] for i in range(n_rows)]
    cols = {
        "time_s": t_out,
        "altitude_ft": Y[:, IH], "velocity_ft_s": Y[:, IV], "flight_path_angle_rad": Y[:, IGAMMA],
        "angle_of_attack_rad": Y[:, IALPHA], "pitch_angle_rad": Y[:, IGAMMA] + Y[:, IALPHA],
        "pitch_rate_rad_s": Y[:, IQ], "throttle": Y[:, IBETA], "throttle_rate_1_s": Y[:, IBETA_DOT],
        "altitude_ref_ft": Y[:, IHD], "altitude_ref_rate_ft_s": Y[:, IHD1], "velocity_ref_ft_s": Y[:, IVD],
        "z2_rad": Y[:, IZ2], "z3_rad_s": Y[:, IZ3], "velocity_error_integral_s": Y[:, IVINT],
    }
    for k in sigs[0]:
        cols[k] = np.array([s[k] for s in sigs])
    for n in NAMES:
        cols[f"{n}_weight_norm"] = np.linalg.norm(Y[:, loop.slices[n]], axis=1)
    cols["nfev"] = np.array([nfev])
    cols["y_final"] = Y[-1].copy()
    return cols
