"""A law of hsavctl/law.py in the compiled core (every law: hsavctl's own are declared the same
way): its record (the run's sizes, its parameters ``k``, the nominal trim, its states' blocks),
its states laid out for a run, and the ``controls`` that hands it its part of the closed loop's
vectors.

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
from pydantic import BaseModel

from hsavctl.control import layout as L, references as R
from hsavctl.control.contract import LawRecord, Sizes
from hsavctl.control.registry import FoundLaw, LawError, _identifier, _line, control_function, where_in
from hsavctl.jit import options
from hsavctl.law import DesignPoint, Law, State, TrimPoint
from hsavctl.numba_cache import specialise
from hsavctl.vehicle.layout import N_PARAMS, N_PLANT, H, V


def _law_controls(law, t, y, u, c, h_cmd, v_cmd, dy, aux, s):
    """(elevator, throttle) commands of a law of hsavctl/law.py (``user_control``, bound per law):
    the measured plant state, what it receives besides (``ref``: control/references.py) in the
    scratch slots S_REF, the law's own states (the block LAW of y), its signals (aux after N_AUX)
    and the nominal model."""
    sz = law.sizes
    ref = s[L.S_REF:L.S_REF + R.N_REF]
    ref[R.H_D] = y[L.H_REF]
    ref[R.H_D1] = y[L.H_REF_D1]
    ref[R.H_D2] = y[L.H_REF_D2]
    ref[R.H_D3] = dy[L.H_REF_D2]  # the filter's third derivative, written before the law's call
    ref[R.V_D] = y[L.V_REF]
    ref[R.V_D1] = y[L.V_REF_D1]
    ref[R.V_D2] = y[L.V_REF_D2]
    ref[R.H_CMD] = h_cmd
    ref[R.V_CMD] = v_cmd
    ref[R.ELEV_DELTA] = u[L.U_ELEV_DELTA]
    ref[R.THR_DELTA] = u[L.U_THR_DELTA]
    ref[R.ELEV_ACTUATOR] = y[L.ELEV_ACT]
    ref[R.THR_ACTUATOR] = y[L.THR_ACT]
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


def _numeric_fields(model: BaseModel, prefix: str, out: dict[str, Any]) -> None:
    """The numeric fields of ``model`` (bools as 0/1) into ``out``, a nested model's as
    ``<section>_<field>`` (``altitude.k1`` -> ``altitude_k1``), in their order."""
    for name in type(model).model_fields:
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            _numeric_fields(value, f"{prefix}{name}_", out)
        elif isinstance(value, bool | int | float) and not (prefix == "" and name == "kind"):
            out[prefix + name] = float(value)


def parameter_values(law: type[Law], params, designed: dict[str, Any]) -> dict[str, Any]:
    """``k``'s fields: the numeric fields of the law's parameters (bools as 0/1; a section's as
    ``<section>_<field>``), in their order, then what its design step returned (floats or float
    arrays)."""
    out: dict[str, Any] = {}
    _numeric_fields(params, "", out)
    for name, value in designed.items():
        if not isinstance(name, str) or not name.isidentifier() or name in out:
            raise LawError(f"{law.__qualname__}.design returned the key {name!r}: each must be a new identifier, "
                           f"not one of its parameters ({', '.join(out)})")
        arr = np.asarray(value, dtype=np.float64)
        out[name] = float(arr) if arr.ndim == 0 else np.ascontiguousarray(arr)
    return out


class StateLayout(NamedTuple):
    """A law's states laid out for one run: each declared state, its offset in ``z`` and its size,
    the initial values and typical sizes of all ``n`` slots."""

    states: tuple[State, ...]
    offsets: tuple[int, ...]
    sizes: tuple[int, ...]
    initial: np.ndarray
    typical: np.ndarray

    @property
    def n(self) -> int:
        return int(self.initial.size)

    def columns(self) -> tuple[str, ...]:
        """The recorded column of each state: its value, or a block's Euclidean norm ``<name>_norm``."""
        return tuple(st.name if size == 1 else f"{st.name}_norm" for st, size in zip(self.states, self.sizes,
                                                                                   strict=True))

    def blocks(self) -> np.ndarray:
        """(offset, size) of each state, an int64 (n_states, 2) array: what the recorder reads."""
        return np.array([self.offsets, self.sizes], dtype=np.int64).T.reshape(len(self.states), 2).copy()

    def offset_of(self, name: str) -> int:
        return self.offsets[[st.name for st in self.states].index(name)]


def state_sizes(cls: type[Law], values: dict[str, Any]) -> dict[str, tuple[int, int]]:
    """(offset, size) of each of the law's states, by name, for a run whose ``k`` has ``values`` (a
    ``size`` given as a name is read from ``k``: hsavctl/law.py State)."""
    out: dict[str, tuple[int, int]] = {}
    o = 0
    for st in cls.states:
        size = st.size
        if isinstance(size, str):
            got = values.get(size)
            if not isinstance(got, float) or not got.is_integer() or got < 0:
                raise LawError(f"{_line(cls)}: {cls.__name__}: state {st.name}: size {size!r} must name a field of k "
                               f"holding a whole number >= 0, got {got!r}")
            size = int(got)
        out[st.name] = (o, size)
        o += size
    return out


def state_layout(cls: type[Law], values: dict[str, Any]) -> StateLayout:
    """The law's states for a run whose design gave ``values`` (``k``'s, and the arrays its states
    start from): a ``size`` or ``initial`` given as a name is read from them (hsavctl/law.py State)."""
    offsets, sizes, initial, typical = [], [], [], []
    where = state_sizes(cls, values)
    for st in cls.states:
        o, size = where[st.name]
        start = st.initial
        if isinstance(start, str):
            if start not in values:
                raise LawError(f"{_line(cls)}: {cls.__name__}: state {st.name}: initial {start!r} is not a field of k "
                               f"({', '.join(values)})")
            start = values[start]
        arr = np.broadcast_to(np.asarray(start, dtype=np.float64), (size,)) if np.ndim(start) == 0 else np.asarray(
            start, dtype=np.float64)
        if arr.shape != (size,):
            raise LawError(f"{_line(cls)}: {cls.__name__}: state {st.name}: its initial value has shape {arr.shape}, "
                           f"its size is {size}")
        offsets.append(o)
        sizes.append(size)
        initial.append(arr)
        typical.append(np.full(size, st.typical))
    return StateLayout(tuple(cls.states), tuple(offsets), tuple(sizes), _joined(initial), _joined(typical))


def _joined(parts: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(0)


def k_values(cls: type[Law], values: dict[str, Any]) -> dict[str, Any]:
    """``k``'s fields: ``values`` less the arrays that only start a block of states (a state's
    ``initial`` names them). The compiled code passes ``k`` by value, and counts a reference to
    each array in it at every right-hand-side evaluation: an array the law does not read costs."""
    starts = {st.initial for st in cls.states if isinstance(st.initial, str)}
    return {name: v for name, v in values.items() if not (name in starts and isinstance(v, np.ndarray))}


def record(found: FoundLaw, sizes: Sizes, values: dict[str, Any], trim: TrimPoint,
           states: StateLayout) -> LawRecord:
    """The law's record for the core: its run's sizes, ``k``, the nominal trim and its states'
    blocks (:meth:`StateLayout.blocks`)."""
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
        rec = _named(module, f"{base}_record", [("sizes", Sizes), ("k", k_type), ("trim", TrimPoint),
                                                ("blocks", np.ndarray)],
                     f"The record of {found.kind} in the compiled core.")
        _RECORDS[key] = (rec, k_type)
        _BINDINGS[rec] = (found, _binding(found, f"law_{base}"))
    rec, k_type = _RECORDS[key]
    return rec(sizes, k_type(**values), trim, states.blocks())


def _binding(found: FoundLaw, name: str) -> Binding:
    """The law's ``control`` and :func:`_law_controls` compiled for inlining (numba IR: no code
    or cache entry of their own; the right-hand side that inlines them is cached under ``name``)."""
    from numba import njit

    control = njit(**options("fma", inline=True, cache=False))(control_function(found.cls))
    return Binding(name, njit(**options(inline=True, cache=False))(
        specialise(_law_controls, name, user_control=control)))


def binding_of(law) -> tuple[FoundLaw, Binding]:
    """The law and binding of a record made by :func:`record`."""
    got = _BINDINGS.get(type(law))
    if got is None:
        raise TypeError(f"{type(law).__name__} is not the record of a controller law (control/plugin.py record)")
    return got


def design_point(model: np.ndarray, trim, scenario, plant_trim) -> DesignPoint:
    """What a law's design step is given (hsavctl/law.py DesignPoint)."""
    return DesignPoint(model=model, trim=trim_point(trim), scenario=scenario, plant_trim=trim_point(plant_trim))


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


def dry_run(found: FoundLaw, law, states: StateLayout, x0: np.ndarray, model: np.ndarray) -> None:
    """Call the law's ``control`` once in Python, at the initial trim with the references held
    there, on arrays of its declared sizes: an index past its states or signals, an exception, or
    a result that is not two numbers is a LawError at its line, before anything is compiled (the
    compiled code does not check indices)."""
    fn = control_function(found.cls)
    cls = found.cls
    ref = np.zeros(R.N_REF)
    ref[R.H_D], ref[R.V_D] = x0[H], x0[V]  # h_d = h, V_d = V: the trim, no command yet
    ref[R.H_CMD], ref[R.V_CMD] = x0[H], x0[V]
    ref[R.ELEV_ACTUATOR], ref[R.THR_ACTUATOR] = law.trim.elevator_rad, law.trim.throttle
    z = states.initial.copy()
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
