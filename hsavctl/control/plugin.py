"""A law of hsavctl/law.py in the compiled core: its record (the run's sizes, its parameters ``k``,
the nominal trim), and the ``controls`` that hands it its part of the closed loop's vectors.

The law's ``control`` is compiled with the core's policy and inlined into :func:`_law_controls`,
which is bound to it in Python (numba_cache.specialise), as each of hsavctl's laws is bound into
the right-hand side (sim/rhs.py ``rhs_of``): a law costs a call of its own, no more.
"""

from __future__ import annotations

import hashlib
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from hsavctl.control import layout as L
from hsavctl.control.contract import LawRecord, Sizes
from hsavctl.control.references import H_D, H_D1, H_D2, H_D3, N_REF, V_D, V_D1
from hsavctl.control.registry import FoundLaw, LawError, _identifier, control_function, where_in
from hsavctl.jit import options
from hsavctl.law import DesignPoint, Law, TrimPoint
from hsavctl.numba_cache import specialise
from hsavctl.vehicle.layout import N_PARAMS, N_PLANT, H, V


def _law_controls(law, t, y, u, c, h_cmd, v_cmd, dy, aux, s):
    """(elevator, throttle) commands of a law of hsavctl/law.py (``user_control``, bound per law):
    the measured plant state, the filtered references in the scratch slots S_REF, the law's own
    states (the block LAW of y), its signals (aux after N_AUX) and the nominal model."""
    sz = law.sizes
    ref = s[L.S_REF:L.S_REF + N_REF]
    ref[H_D] = y[L.H_REF]
    ref[H_D1] = y[L.H_REF_D1]
    ref[H_D2] = y[L.H_REF_D2]
    ref[H_D3] = dy[L.H_REF_D2]  # the filter's third derivative, written before the law's call
    ref[V_D] = y[L.V_REF]
    ref[V_D1] = y[L.V_REF_D1]
    o = sz.law_y
    n = sz.law_n
    for i in range(o, o + n):
        dy[i] = 0.0
    elev, thr = user_control(t, y[:N_PLANT], ref, law.trim, law.k, y[o:o + n], dy[o:o + n],
                             aux[L.N_AUX:L.N_AUX + sz.law_signals], c[L.C_NOMINAL:L.C_NOMINAL + N_PARAMS])
    if not (math.isfinite(elev) and math.isfinite(thr)):
        aux[L.A_LAW_FAULT] = 1.0
    aux[L.A_V_ERR] = y[L.V_REF] - y[V]
    return elev, thr


user_control: Callable[..., tuple[float, float]] = None  # type: ignore[assignment]  # bound per law by :func:`controls_of`


class Binding(NamedTuple):
    """A law's place in the core: the name of its compiled variant and its ``controls``."""

    name: str
    controls: Any


_RECORDS: dict[tuple, tuple[type, type]] = {}  # (kind, digest, k's fields, which are arrays) -> (record, k) types
_BINDINGS: dict[type, tuple[FoundLaw, Binding]] = {}  # record type -> its law and binding


def _named(module_name: str, name: str, fields: list[tuple[str, Any]], doc: str) -> type:
    """A NamedTuple class registered as ``<module>.<name>``: numba's cache index pickles the
    argument types by name, and the law's module is loaded again under the same name."""
    cls = NamedTuple(name, fields)  # type: ignore[misc]  # a record type per law, built at run time
    cls.__module__ = module_name
    cls.__qualname__ = name
    cls.__doc__ = doc
    module = sys.modules.get(module_name)
    if module is not None:
        setattr(module, name, cls)
    return cls


def parameter_values(law: type[Law], params, designed: dict[str, Any]) -> dict[str, Any]:
    """``k``'s fields: the numeric fields of the law's parameters (bools as 0/1), in their order,
    then what its design step returned (floats or float arrays)."""
    out: dict[str, Any] = {}
    for name in type(params).model_fields:
        value = getattr(params, name)
        if isinstance(value, bool | int | float) and name != "kind":
            out[name] = float(value)
    for name, value in designed.items():
        if not isinstance(name, str) or not name.isidentifier() or name in out:
            raise LawError(f"{law.__qualname__}.design returned the key {name!r}: each must be a new identifier, "
                           f"not one of its parameters ({', '.join(out)})")
        arr = np.asarray(value, dtype=np.float64)
        out[name] = float(arr) if arr.ndim == 0 else np.ascontiguousarray(arr)
    return out


def record(found: FoundLaw, sizes: Sizes, values: dict[str, Any], trim: TrimPoint) -> LawRecord:
    """The law's record for the core: its run's sizes, ``k`` and the nominal trim."""
    arrays = tuple(isinstance(v, np.ndarray) for v in values.values())
    key = (found.kind, found.digest, tuple(values), arrays)
    if key not in _RECORDS:
        # Names fixed by the law's source and k's fields, the same in every process: numba's cache
        # index of a compiled variant names these types, and one variant holds one k.
        spec = hashlib.sha256(repr((tuple(values), arrays)).encode()).hexdigest()[:8]
        base = f"{_identifier(found.cls.__name__)}_{found.digest[:8]}_{spec}"
        module = found.cls.__module__
        k_fields = [(n, np.ndarray if a else float) for n, a in zip(values, arrays, strict=True)]
        k_type = _named(module, f"{base}_k", k_fields, f"The parameters k of {found.kind}.")
        rec = _named(module, f"{base}_record", [("sizes", Sizes), ("k", k_type), ("trim", TrimPoint)],
                     f"The record of {found.kind} in the compiled core.")
        _RECORDS[key] = (rec, k_type)
        _BINDINGS[rec] = (found, _binding(found, f"law_{base}"))
    rec, k_type = _RECORDS[key]
    return rec(sizes, k_type(**values), trim)


def _binding(found: FoundLaw, name: str) -> Binding:
    """The law's ``control`` and :func:`_law_controls` compiled for inlining (numba IR: no code
    or cache entry of their own; the right-hand side that inlines them is cached under ``name``)."""
    from numba import njit

    control = njit(**options("fma", inline=True, cache=False))(control_function(found.cls))
    return Binding(name, njit(**options(inline=True, cache=False))(
        specialise(_law_controls, name, user_control=control)))


def binding_of(law) -> tuple[FoundLaw, Binding] | None:
    """The law and binding of a record made by :func:`record` (None for hsavctl's own laws' records)."""
    return _BINDINGS.get(type(law))


def design_point(model: np.ndarray, trim, scenario) -> DesignPoint:
    """What a law's design step is given (hsavctl/law.py DesignPoint)."""
    return DesignPoint(model=model, trim=trim_point(trim), scenario=scenario)


def trim_point(trim) -> TrimPoint:
    """A trim (vehicle/trim.py Trim) as the law receives it."""
    return TrimPoint(velocity_ft_s=trim.velocity_ft_s, flight_path_angle_rad=trim.flight_path_angle_rad,
                     altitude_ft=trim.altitude_ft, angle_of_attack_rad=trim.alpha_rad,
                     pitch_angle_rad=trim.pitch_angle_rad, elevator_rad=trim.elevator_rad, throttle=trim.throttle)


_AT = (re.compile(r'File "([^"]+)", line (\d+)'), re.compile(r" at (/\S+) \((\d+)\)"))


def compile_error(exc: BaseException, found: FoundLaw) -> LawError:
    """numba's error compiling a law, as a LawError at the first line it names in the law's file
    (else the law's file), with numba's first message line about it."""
    text = str(exc)
    where = str(found.source or found.kind)
    places = [(m.start(), m.group(1), m.group(2)) for pattern in _AT for m in pattern.finditer(text)]
    for _, path, line in sorted(places):
        if found.source is not None and Path(path).resolve() == found.source:
            where = f"{found.source}:{line}"
            break
    lines = [ln.strip() for ln in text.splitlines()]
    first = next((ln for ln in lines if ln and not ln.startswith(("Failed in", "File", "During"))),
                 lines[0] if lines else "")
    return LawError(f"{where}: {found.cls.__name__}.control does not compile (numba {type(exc).__name__}): {first}")


def dry_run(found: FoundLaw, law, x0: np.ndarray, model: np.ndarray) -> None:
    """Call the law's ``control`` once in Python, at the initial trim with the references held
    there, on arrays of its declared sizes: an index past its states or signals, an exception, or
    a result that is not two numbers is a LawError at its line, before anything is compiled (the
    compiled code does not check indices)."""
    fn = control_function(found.cls)
    cls = found.cls
    ref = np.zeros(N_REF)
    ref[H_D], ref[V_D] = x0[H], x0[V]  # h_d = h, V_d = V: the trim, no command yet
    z = np.array([st.initial for st in cls.states], dtype=np.float64)
    args = (0.0, x0[:N_PLANT].copy(), ref, law.trim, law.k, z, np.zeros(z.size), np.zeros(len(cls.signals)),
            model.copy())
    try:
        got = fn(*args)
    except Exception as exc:  # noqa: BLE001 - a law's own code may raise anything: a LawError at its line
        raise LawError(f"{where_in(exc, found.source) if found.source else found.kind}: {cls.__name__}.control "
                       f"failed at the initial trim: {type(exc).__name__}: {exc}") from None
    if not (isinstance(got, tuple) and len(got) == 2 and all(isinstance(v, int | float) for v in got)):
        raise LawError(f"{_where(fn)}: {cls.__name__}.control must return (elevator_cmd_rad, throttle_cmd), "
                       f"two numbers; it returned {got!r}")


def _where(fn) -> str:
    code = fn.__code__
    return f"{code.co_filename}:{code.co_firstlineno}"
