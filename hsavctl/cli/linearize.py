"""``hsavctl linearize``: the plant linearised at a trim (modes, zeros, ranks), or a scenario's
closed loop linearised at its trim."""

from __future__ import annotations

import json
import math
from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors
from hsavctl.errors import InputError


def _uncertainty(items: list[str]) -> dict[str, float] | None:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise InputError(f"--uncertainty {item}: expected NAME=NUMBER, e.g. c_m_alpha=0.2") from None
        if not sep:
            raise InputError(f"--uncertainty {item}: expected NAME=NUMBER, e.g. c_m_alpha=0.2")
    return out or None


def _fmt(v: float | None, spec: str = ".4g") -> str:
    return "-" if v is None else format(v, spec)


def _print_modes(modes, shares=None) -> None:
    typer.echo(f"  {'mode':<22} {'eigenvalue [1/s]':>30} {'wn [rad/s]':>11} {'damping':>9} "
               f"{'double [s]':>11} {'half [s]':>10}")
    for i, m in enumerate(modes):
        ev = m.eigenvalue
        text = f"{ev.real: .6g}" + (f" {'+' if ev.imag >= 0 else '-'} {abs(ev.imag):.6g}j" if ev.imag else "")
        line = (f"  {m.name:<22} {text:>30} {m.natural_frequency_rad_s:>11.5g} {_fmt(m.damping):>9} "
                f"{_fmt(m.time_to_double_s):>11} {_fmt(m.time_to_half_s):>10}")
        if shares is not None:
            line += "  " + shares[i]
        typer.echo(line)


def _print_plant(lm) -> None:
    tr = lm.trim
    typer.echo(f"{lm.vehicle} linearised at {tr.altitude_ft:.1f} ft, {tr.velocity_ft_s:.2f} ft/s, flight-path "
               f"angle {math.degrees(tr.flight_path_angle_rad):.3f} deg"
               + (f", uncertainty {lm.uncertainty}" if lm.uncertainty else "")
               + (f", velocity held by the PI autothrottle {lm.velocity_loop}" if lm.velocity_loop else ""))
    typer.echo(f"  trim: alpha {math.degrees(tr.alpha_rad):.4f} deg, throttle {tr.throttle:.5f}, "
               f"elevator {math.degrees(tr.elevator_rad):.4f} deg")
    typer.echo(f"  states  {', '.join(lm.states)}\n  inputs  {', '.join(lm.inputs)}\n"
               f"  outputs {', '.join(lm.outputs)}")
    _print_modes(lm.modes)
    for zs in lm.channel_zeros:
        zeros = ", ".join(f"{z.value.real:.6g}" + (f"{z.value.imag:+.6g}j" if z.value.imag else "")
                          + (" (RHP)" if z.right_half_plane else "") for z in zs.zeros) or "none"
        typer.echo(f"  zeros of {zs.output} / {zs.input}: {zeros}  [minimal order {zs.minimal_order}, "
                   f"relative degree {zs.relative_degree}]")
    tf = lm.transfer_function("altitude_ft", "elevator_rad", minimal=True)
    roots = lambda zs: ", ".join(f"{z.real:.6g}" + (f"{z.imag:+.6g}j" if z.imag else "") for z in zs) or "none"  # noqa: E731
    typer.echo(f"  minimal altitude_ft / elevator_rad: gain {tf.gain:.6g}, poles {roots(tf.poles)}; zeros "
               f"{roots(tf.zeros)}; cancelled {roots(tf.removed_poles)}")
    ctrb, obsv = lm.ranks
    typer.echo(f"  controllability rank {ctrb} of {len(lm.states)}, observability rank {obsv} of {len(lm.states)}")


def _print_closed_loop(cl) -> None:
    held = f"its adapted states ({', '.join(cl.adapted)}) " + (
        "frozen at their initial values" if cl.frozen_weights else "linearised with their update laws")
    typer.echo(f"closed loop of {cl.scenario} ({cl.controller}) at its trim" + (f", {held}" if cl.adapted else "")
               + f": {len(cl.states)} states")
    groups = dict(zip(cl.states, cl.groups, strict=True))
    shares = []
    for m in cl.modes:
        g: dict[str, float] = {}
        for s, v in m.participation.items():
            g[groups[s]] = g.get(groups[s], 0.0) + v
        shares.append(", ".join(f"{k} {v:.2f}" for k, v in sorted(g.items(), key=lambda kv: -kv[1]) if v >= 0.1))
    _print_modes(cl.modes, shares)
    worst = max(cl.residual.items(), key=lambda kv: abs(kv[1]), default=("-", 0.0))
    typer.echo(f"  largest derivative at the linearisation point: d/dt {worst[0]} = {worst[1]:.3g}")


OUT_FORMATS = (".mat", ".npz")  # --out: MATLAB (LinearModel.save_mat) or numpy (save_npz), by the suffix


def _check_out(out: Path | None) -> None:
    if out is not None and out.suffix not in OUT_FORMATS:
        raise InputError(f"--out {out}: the file must end in .mat (MATLAB) or .npz (numpy)")


def _held_at_scenario(scenario: Path, adaptive: bool, given: tuple, out: Path | None):
    """The plant at ``scenario``'s initial condition with that scenario's PI autothrottle closed."""
    from hsavctl.analysis.linear import linearize
    from hsavctl.api import load_scenario, vehicle_of

    if adaptive:
        raise InputError("--adaptive: not with --hold-velocity (only the velocity loop is closed)")
    for value, flag in zip(given, ("--altitude-ft", "--velocity-ft-s"), strict=True):
        if value is not None:
            raise InputError(f"{flag}: not with --scenario (the scenario's initial condition is used)")
    _check_out(out)
    scen = load_scenario(scenario)
    veh = vehicle_of(scen)
    loop = getattr(scen.controller, "velocity", None)
    if loop is None or not hasattr(loop, "kp"):
        raise InputError(f"--hold-velocity: controller kind {scen.controller.kind} has no PI velocity loop")
    ini = scen.initial
    lm = linearize(ini.altitude_ft, ini.velocity_ft_s, ini.flight_path_angle_deg, vehicle=veh,
                   uncertainty=scen.uncertainty)
    return lm.hold_velocity(loop.kp, loop.ki, loop.error_scale_ft_s)


def linearize_cmd(
    altitude_ft: float | None = typer.Option(None, "--altitude-ft", help="Altitude h [ft]."),
    velocity_ft_s: float | None = typer.Option(None, "--velocity-ft-s", help="Velocity V [ft/s]."),
    flight_path_angle_deg: float = typer.Option(0.0, "--flight-path-angle-deg", help="Flight-path angle [deg]."),
    vehicle: str = typer.Option("winged-cone", "--vehicle", help="Vehicle name or YAML path."),
    uncertainty: list[str] = typer.Option([], "--uncertainty", help="NAME=VALUE relative error of the plant "
                                          "(as a scenario's uncertainty section, e.g. c_m_alpha=0.2); repeatable."),
    scenario: Path | None = typer.Option(None, "--scenario", help="Linearise this scenario's closed loop at "
                                            "its trim instead (the law's adapted states, the DSC's network "
                                            "weights, frozen at their initial values)."),
    adaptive: bool = typer.Option(False, "--adaptive", help="With --scenario: keep the law's adapted states "
                                  "(the network weights) as states, the update laws linearised too."),
    hold_velocity: bool = typer.Option(False, "--hold-velocity", help="Close only the PI autothrottle around the "
                                       "plant (kp 0.6, ki 0.8 1/s, error unit 5 ft/s; with --scenario, that "
                                       "scenario's velocity loop at its initial condition): inputs elevator_rad "
                                       "and velocity_ref_ft_s."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of tables."),
    out: Path | None = typer.Option(None, "--out", help="Also write A, B, C, D, the names, the trim and the "
                                       "operating point to this file: .mat (MATLAB, scipy.io.savemat) or .npz."),
) -> None:
    """Linearise the plant at its trim: A, B, C, D, the modes (short period, phugoid, height mode,
    engine), the zeros of altitude and flight-path angle to the elevator, and the ranks. With
    --scenario, the closed loop of the scenario's controller and its eigenvalues.

    Exit codes: 0 done; 2 bad input or no trim at the condition."""
    with handle_errors():
        if scenario is not None and hold_velocity:
            lm = _held_at_scenario(scenario, adaptive, (altitude_ft, velocity_ft_s), out)
        elif scenario is not None:
            from hsavctl.analysis.closed_loop import linearize_closed_loop
            from hsavctl.api import load_scenario, vehicle_of

            for given, flag in ((altitude_ft, "--altitude-ft"), (velocity_ft_s, "--velocity-ft-s")):
                if given is not None:
                    raise InputError(f"{flag}: not with --scenario (the scenario's initial condition is used)")
            if out is not None:
                raise InputError("--out: only for the plant's linear model, not with --scenario")
            scen = load_scenario(scenario)
            veh = vehicle_of(scen)
            cl = linearize_closed_loop(scen, veh, frozen_weights=not adaptive)
            if as_json:
                typer.echo(json.dumps(cl.as_dict(), indent=2))
            else:
                _print_closed_loop(cl)
            return
        else:
            if adaptive:
                raise InputError("--adaptive: only with --scenario")
            if altitude_ft is None or velocity_ft_s is None:
                raise InputError("give --altitude-ft and --velocity-ft-s (or --scenario FILE for a closed loop)")
            from hsavctl.config.condition import check_condition

            check_condition(altitude_ft, velocity_ft_s, flight_path_angle_deg, flag=True)
            _check_out(out)
            from hsavctl.analysis.linear import linearize

            lm = linearize(altitude_ft, velocity_ft_s, flight_path_angle_deg, vehicle=vehicle,
                           uncertainty=_uncertainty(uncertainty))
            if hold_velocity:
                lm = lm.hold_velocity()
        if out is not None:
            if not out.parent.is_dir():
                raise InputError(f"--out {out}: no folder {out.parent}")
            (lm.save_mat if out.suffix == ".mat" else lm.save_npz)(out)
    if as_json:
        typer.echo(json.dumps(lm.as_dict(), indent=2))
    else:
        _print_plant(lm)
        if out is not None:
            typer.echo(str(out))


def register(app: typer.Typer) -> None:
    app.command("linearize")(linearize_cmd)
