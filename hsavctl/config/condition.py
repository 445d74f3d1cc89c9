"""The flight conditions hsavctl accepts: one set of bounds, a scenario's ``initial`` section
(:class:`~hsavctl.config.schema.Initial`), for ``trim``, ``linearize``, ``envelope`` and scenarios alike."""

from __future__ import annotations

import math
import numbers

from hsavctl.errors import InputError

__all__ = ["NAMES", "condition_problem", "check_condition", "altitude_range_ft"]

NAMES = ("altitude_ft", "velocity_ft_s", "flight_path_angle_deg")
_INSIDE = {"altitude_ft": 1.0, "velocity_ft_s": 1.0, "flight_path_angle_deg": 0.0}  # a valid stand-in


def condition_problem(name: str, value) -> str | None:
    """What is wrong with ``value`` for the flight-condition field ``name`` (None when it is within
    the bounds of a scenario's ``initial`` section), e.g. ``"must be at most 400000, got 1e+308"``."""
    from pydantic import ValidationError

    from hsavctl.config.schema import Initial

    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return f"must be a number, got {value!r}"
    if not math.isfinite(value):
        return f"must be a finite number, got {value}"
    try:
        Initial.model_validate({**_INSIDE, name: value})
    except ValidationError as exc:
        msg = exc.errors(include_url=False)[0]["msg"]
        msg = msg.replace("Input should be", "must be")
        return f"{msg}, got {value:g}"
    return None


def check_condition(altitude_ft, velocity_ft_s, flight_path_angle_deg=0.0, *, flag: bool = False) -> None:
    """Raise :class:`InputError` ``<name>: <what is wrong>`` for the first value outside the bounds
    (``flag``: named as the CLI's option, ``--altitude-ft``)."""
    for name, value in zip(NAMES, (altitude_ft, velocity_ft_s, flight_path_angle_deg), strict=True):
        problem = condition_problem(name, value)
        if problem is not None:
            shown = "--" + name.replace("_", "-") if flag else name
            raise InputError(f"{shown}: {problem}")


def altitude_range_ft() -> tuple[float, float]:
    """The lowest and highest altitude of the bounds (the lowest one excluded) [ft]."""
    from hsavctl.config.schema import Initial

    meta = Initial.model_fields["altitude_ft"].metadata
    lo = next(float(m.gt) for m in meta if getattr(m, "gt", None) is not None)
    hi = next(float(m.le) for m in meta if getattr(m, "le", None) is not None)
    return lo, hi
