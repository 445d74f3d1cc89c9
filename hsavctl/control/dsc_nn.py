"""The paper's dynamic surface controller with four RBF networks (paper eqs. 12-32), flying the
altitude through the elevator, with the PI velocity loop on the throttle (docs/design-choices.md):
kind ``dsc-nn``, a law of hsavctl/law.py. The nominal-model variant (control/dsc_nominal.py) flies
the same steps without the networks."""

from __future__ import annotations

from typing import Any

import numpy as np

from hsavctl.config.controllers import DscNnController
from hsavctl.control.common import (
    O_GF1,
    SURFACE_SIGNALS,
    TERM_SIGNALS,
    guidance,
    loop_numbers,
    report_surfaces,
    report_terms,
)
from hsavctl.control.law_parts import velocity_pi
from hsavctl.control.rbf import rbf_eval_update
from hsavctl.declarations import NETWORKS
from hsavctl.jit import compiled
from hsavctl.law import DesignPoint, Law, State
from hsavctl.vehicle.layout import ALPHA, BETA, GAMMA, H, Q, V
from hsavctl.vehicle.model import strict_feedback_terms

Z2, Z3, V_INT = 0, 1, 2  # the law's states in z: the DSC filters, the PI loop's integral
W0 = 3  # then the networks' weights, gf1, g1, gf3, g3 (their sizes per run)

FILTER_STATES = (
    State("z2_rad", "rad", "DSC filter state z2 (paper eq. 20), z2(0) = x2(0)", initial="z2_initial",
          mode="DSC filters", scale=1e-3),
    State("z3_rad_s", "rad/s", "DSC filter state z3 (paper eq. 24), z3(0) = x3(0) = q(0) = 0",
          mode="DSC filters", scale=1e-3),
    State("velocity_error_integral_s", "s", "integral of the scaled velocity error e_V (starts at 0: without trim "
          "feed-forward the integrator builds the trim throttle up from zero)", mode="velocity integrator", scale=1.0),
)
WEIGHT_STATES = tuple(
    State(f"{n}_weight", "1", f"weights of the {n} network", size=f"n_{n}",
          initial=f"w0_{n}", mode=f"network {n}", scale=1e-3, adaptive=True) for n in NETWORKS)


@compiled("fma", inline=True)
def dsc_elevator(x: np.ndarray, ref: np.ndarray, k: Any, z: np.ndarray, dz: np.ndarray, out: np.ndarray,
                 model: np.ndarray) -> float:
    """Elevator command of the DSC (paper eqs. 12-32); writes z2', z3' and, with networks
    (``k.networks`` 1), the weight derivatives into ``dz``. Without networks (kind dsc-nominal),
    the nominal model's f1/g1, 1/g1, f3/g3 and 1/g3 at the measured state replace the four
    networks, with no adaptation. The centres are (d, N): N nodes.

    Each network is evaluated together with its update law (eqs. 18, 19, 31, 32) in one pass over
    its nodes: the coefficient each law multiplies the basis by (S1, -S1 yr', S3, -S3 z3') is
    known before that network is needed, in the order gf1, g1 (step 1), then gf3, g3 (step 3).
    Whether the networks fly is a run-time flag: one body for both kinds."""
    networks = k.networks > 0.0
    x1 = x[GAMMA]
    x2 = x[GAMMA] + x[ALPHA]  # pitch angle theta
    x3 = x[Q]
    u1 = (x1 - k.x1_centre) / k.x1_half  # the networks' scaled inputs (x - centre) / half_range
    u2 = (x2 - k.x2_centre) / k.x2_half
    u3 = (x3 - k.x3_centre) / k.x3_half

    yr, yr_dot = guidance(x, ref, k.altitude_k_h, k.gamma_d_max)
    s1 = x1 - yr
    s3 = x3 - z[Z3]
    o1 = W0
    o2 = o1 + int(k.n_gf1)
    o3 = o2 + int(k.n_g1)
    o4 = o3 + int(k.n_gf3)
    o5 = o4 + int(k.n_g3)
    terms = out[O_GF1:O_GF1 + 4]  # the nominal model's f1, g1, f3, g3, before the outputs go there
    if networks:
        gf1 = rbf_eval_update(z[o1:o2], k.c_gf1, k.inv_eta2_gf1, u1, u2, u3, k.gain_gf1, k.sigma_gf1, s1, dz[o1:o2])
        g1 = rbf_eval_update(z[o2:o3], k.c_g1, k.inv_eta2_g1, u1, u2, u3, k.gain_g1, k.sigma_g1, -s1 * yr_dot,
                             dz[o2:o3])
    else:
        strict_feedback_terms(x1, x2, x3, x[V], x[H], x[BETA], model, terms)
        gf1 = terms[0] / terms[1]
        g1 = 1.0 / terms[1]

    # Step 1 (eqs. 12-20).
    x2_bar = -gf1 + g1 * yr_dot - k.altitude_k1 * s1
    z2_dot = (x2_bar - z[Z2]) / k.altitude_tau2_s
    # Step 2 (eqs. 21-24).
    s2 = x2 - z[Z2]
    x3_bar = -k.altitude_k2 * s2 + z2_dot
    z3_dot = (x3_bar - z[Z3]) / k.altitude_tau3_s
    # Step 3 (eqs. 25-30).
    if networks:
        gf3 = rbf_eval_update(z[o3:o4], k.c_gf3, k.inv_eta2_gf3, u1, u2, u3, k.gain_gf3, k.sigma_gf3, s3, dz[o3:o4])
        g3 = rbf_eval_update(z[o4:o5], k.c_g3, k.inv_eta2_g3, u1, u2, u3, k.gain_g3, k.sigma_g3, -s3 * z3_dot,
                             dz[o4:o5])
    else:
        gf3 = terms[2] / terms[3]
        g3 = 1.0 / terms[3]
    elevator = -gf3 + g3 * z3_dot - k.altitude_k3 * s3

    dz[Z2] = z2_dot
    dz[Z3] = z3_dot
    report_surfaces(out, yr, yr_dot, s1, s2, s3, x2_bar, x3_bar)
    report_terms(out, gf1, g1, gf3, g3, z3_dot)
    return elevator


def dsc_control(t, x, ref, trim, k, z, dz, out, model):
    """(elevator, throttle) commands of kinds dsc-nn and dsc-nominal: the DSC, the PI loop."""
    elevator = dsc_elevator(x, ref, k, z, dz, out, model)
    throttle, dz[V_INT] = velocity_pi(x, ref, z[V_INT], k.velocity_kp, k.velocity_ki, k.velocity_error_scale_ft_s,
                                      k.throttle_ff)
    return elevator, throttle


def network_numbers(cfg, point: DesignPoint) -> dict[str, Any]:
    """The networks' numbers in ``k`` (control/weights.py fits them on the nominal model at trim):
    per network its centres (d, N), node count, initial weights, 1 / eta^2, gain, sigma and fit
    error; the inputs' scaling; ``networks`` 1. ``cfg`` None: the placeholders of a kind without
    networks (no nodes, ``networks`` 0), so that both kinds share one body."""
    if cfg is None:
        out: dict[str, Any] = {"networks": 0.0}
        for n, d in zip(NETWORKS, (2, 2, 3, 2), strict=True):
            out.update({f"c_{n}": np.zeros((d, 1)), f"n_{n}": 0.0, f"inv_eta2_{n}": 0.0, f"gain_{n}": 0.0,
                        f"sigma_{n}": 0.0})
        out.update({f"x{i + 1}_centre": 0.0 for i in range(3)})
        out.update({f"x{i + 1}_half": 1.0 for i in range(3)})
        return out
    from hsavctl.control.weights import build_networks

    nets = build_networks(cfg, point.model, point.trim)
    out = {"networks": 1.0}
    for n in NETWORKS:
        net = getattr(cfg, n)
        out.update({f"c_{n}": np.ascontiguousarray(nets.centres[n].T), f"n_{n}": float(nets.centres[n].shape[0]),
                    f"w0_{n}": nets.weights[n], f"inv_eta2_{n}": 1.0 / (net.width * net.width),
                    f"gain_{n}": net.gain, f"sigma_{n}": net.sigma, f"fit_rms_{n}": nets.fit_rms[n]})
    out.update({f"x{i + 1}_centre": float(nets.scale_centre[i]) for i in range(3)})
    out.update({f"x{i + 1}_half": float(nets.scale_half[i]) for i in range(3)})
    return out


def filter_start(point: DesignPoint) -> dict[str, float]:
    """z2(0) = x2(0), the pitch angle the plant starts at (paper eq. 20)."""
    return {"z2_initial": point.plant_trim.pitch_angle_rad}


class DscNn(Law):
    description = "the paper's dynamic surface controller with four RBF networks, PI velocity loop"
    Parameters = DscNnController
    states = (*FILTER_STATES, *WEIGHT_STATES)
    signals = (*SURFACE_SIGNALS, *TERM_SIGNALS)
    control = staticmethod(dsc_control)

    @staticmethod
    def design(params, point):
        return {**loop_numbers(params, point), **filter_start(point), **network_numbers(params.networks, point)}

    @staticmethod
    def stiff_rates(k):
        """z2' = (x2_bar - z2) / tau2 and z3' = (x3_bar - z3) / tau3 (paper eqs. 20, 24)."""
        return {"z2_rad": 1.0 / k.altitude_tau2_s, "z3_rad_s": 1.0 / k.altitude_tau3_s}

    @staticmethod
    def run_info(k):
        return {"network_fit_relative_rms": {n: getattr(k, f"fit_rms_{n}") for n in NETWORKS}}
