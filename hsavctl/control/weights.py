"""Network centres and initial weights from the scenario (docs/design-choices.md): centres over the
scaled input box, and weights either zero or a least-squares fit to the nominal model's
f1/g1, 1/g1, f3/g3 and 1/g3 over that box at the trim velocity, altitude and throttle."""

from __future__ import annotations

import functools
import hashlib
import logging
import math
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hsavctl import logs
from hsavctl.config.schema import Networks
from hsavctl.control.rbf import diagonal_centres, grid_centres, least_squares_weights, sobol_centres
from hsavctl.control.sobol import scrambled_sobol
from hsavctl.vehicle.model import strict_feedback_terms

NETWORK_NAMES = ("gf1", "g1", "gf3", "g3")
NETWORK_DIMS = {"gf1": 2, "g1": 2, "gf3": 3, "g3": 2}


class TrimLike(Protocol):
    """The trim the fit is centred on: vehicle/trim.py Trim, or hsavctl/law.py TrimPoint."""

    @property
    def altitude_ft(self) -> float: ...
    @property
    def velocity_ft_s(self) -> float: ...
    @property
    def flight_path_angle_rad(self) -> float: ...
    @property
    def pitch_angle_rad(self) -> float: ...
    @property
    def throttle(self) -> float: ...


@dataclass(frozen=True)
class NetworkSet:
    centres: dict[str, np.ndarray]  # name -> (N, d) in scaled units
    weights: dict[str, np.ndarray]  # name -> (N,) initial weights
    fit_rms: dict[str, float]  # name -> rms error of the fit relative to the target's rms (0 for zero start)
    scale_centre: np.ndarray  # (3,) x centre of the scaled box [rad, rad, rad/s]
    scale_half: np.ndarray  # (3,) half ranges


def build_networks(cfg: Networks, nominal_p: np.ndarray, tr: TrimLike) -> NetworkSet:
    """Centres and initial weights of the four networks for the nominal vehicle ``nominal_p``.

    A pure function of its arguments and of the code that computes it, memoised in memory and on
    disk (``_cache_dir()``, keyed by the arguments and by ``fit_code_hash()``), because the
    least-squares fit costs more than a whole simulation.
    """
    key = _cache_key(cfg, nominal_p, tr)
    hit = _MEMO.get(key)
    if hit is None:
        hit = _load(key)
        if hit is None:
            t0 = time.perf_counter()
            hit = _build_networks(cfg, nominal_p, tr)
            _store(key, hit)
            logs.event(_LOG, logging.INFO, "networks fitted in %.2f s (stored in the cache %s)",
                       time.perf_counter() - t0, _cache_dir(), cached=False, fit_s=time.perf_counter() - t0)
        else:
            logs.event(_LOG, logging.INFO, "networks loaded from the cache %s", _cache_dir(), cached=True)
        _MEMO[key] = hit
    else:
        logs.event(_LOG, logging.DEBUG, "networks reused from this process's memory", cached=True)
    return hit


_MEMO: dict[str, NetworkSet] = {}
_LOG = logs.get_logger("networks")


def _cache_dir() -> Path:
    from hsavctl import cache_root

    return Path(cache_root()) / "networks" / fit_code_hash()


_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the hsavctl package folder
_IMPORT = re.compile(r"^[ \t]*(?:from[ \t]+(hsavctl[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)"
                     r"|import[ \t]+(hsavctl[\w.]*))", re.M)


def _run_time_lines(text: str) -> str:
    """``text`` without the bodies of ``if TYPE_CHECKING:`` blocks (imports for the type checker
    only: the fit never runs them)."""
    out, skip = [], None
    for line in text.splitlines():
        indent = len(line) - len(line.lstrip())
        if skip is not None and (not line.strip() or indent > skip):
            continue
        skip = None
        if line.split("#", 1)[0].strip() in ("if TYPE_CHECKING:", "if typing.TYPE_CHECKING:"):
            skip = indent
            continue
        out.append(line)
    return "\n".join(out)


def fit_sources(package_dir: Path = _PACKAGE_DIR) -> list[Path]:
    """The source files the fit runs: this module and every hsavctl module it imports, directly or
    through another (the vehicle model and its layout, trim, the RBF basis, the schema), with
    their packages' ``__init__`` files, found by reading import statements; sorted.

    The top-level ``hsavctl/__init__.py`` is left out: it only says where the cache lives, its
    ``__version__`` enters ``fit_code_hash()`` directly, and following its (lazy) public exports
    would make every module of the package part of the key.
    """
    start = package_dir / "control" / "weights.py"
    seen, todo = {start}, [start]
    while todo:
        text = _run_time_lines(todo.pop().read_text(encoding="utf-8"))
        for m in _IMPORT.finditer(text):
            base = (m.group(1) or m.group(3)).split(".")[1:]
            found = [_module_file(package_dir, base[:k]) for k in range(1, len(base) + 1)]
            if m.group(1) and (not base or found[-1] is None or found[-1].name == "__init__.py"):
                # from hsavctl.package import a, b: a and b may be modules themselves
                names = (n.split(" as ")[0].strip() for n in m.group(2).split("#")[0].strip("()").split(","))
                found += [_module_file(package_dir, [*base, n]) for n in names if n.isidentifier()]
            for path in found:
                if path is not None and path not in seen:
                    seen.add(path)
                    todo.append(path)
    return sorted(seen)


def _module_file(package_dir: Path, parts: list[str]) -> Path | None:
    """The file of module ``hsavctl.<parts>`` (a package's ``__init__.py``), None for anything else."""
    folder = package_dir.joinpath(*parts)
    for path in (folder.with_suffix(".py"), folder / "__init__.py"):
        if path.is_file():
            return path
    return None


@functools.cache
def fit_code_hash(package_dir: Path = _PACKAGE_DIR) -> str:
    """A hash of everything the fit depends on besides its arguments: hsavctl's version, the source
    of every module in ``fit_sources()``, and the versions of Python, numpy (the random stream of
    the Sobol scrambling, the linear algebra) and numba (the compiled model) that compute it."""
    import numba

    from hsavctl import __version__

    h = hashlib.sha256(f"hsavctl {__version__}; python {sys.version_info[:2]}; numpy {np.__version__}; "
                       f"numba {numba.__version__}".encode())
    for path in fit_sources(package_dir):
        h.update(path.relative_to(package_dir).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _cache_key(cfg: Networks, nominal_p: np.ndarray, tr: TrimLike) -> str:
    h = hashlib.sha256(cfg.model_dump_json().encode())
    h.update(np.ascontiguousarray(nominal_p, dtype=np.float64).tobytes())
    h.update(np.array([tr.flight_path_angle_rad, tr.pitch_angle_rad, tr.velocity_ft_s, tr.altitude_ft,
                       tr.throttle], dtype=np.float64).tobytes())
    return h.hexdigest()[:32]


def _load(key: str) -> NetworkSet | None:
    path = _cache_dir() / f"{key}.npz"
    try:
        with np.load(path) as z:
            return NetworkSet(
                centres={n: z[f"c_{n}"] for n in NETWORK_NAMES},
                weights={n: z[f"w_{n}"] for n in NETWORK_NAMES},
                fit_rms={n: float(z[f"rms_{n}"]) for n in NETWORK_NAMES},
                scale_centre=z["scale_centre"], scale_half=z["scale_half"])
    except (OSError, KeyError, ValueError):
        return None


def _store(key: str, ns: NetworkSet) -> None:
    """Write the cache entry atomically; a cache that cannot be written is only slower."""
    folder = _cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{key}.{os.getpid()}.npz"
        arrays: dict[str, Any] = {f"c_{n}": ns.centres[n] for n in NETWORK_NAMES}
        arrays.update({f"w_{n}": ns.weights[n] for n in NETWORK_NAMES})
        arrays.update({f"rms_{n}": np.float64(ns.fit_rms[n]) for n in NETWORK_NAMES})
        np.savez(tmp, scale_centre=ns.scale_centre, scale_half=ns.scale_half, **arrays)
        os.replace(tmp, folder / f"{key}.npz")
    except OSError:
        pass


def _build_networks(cfg: Networks, nominal_p: np.ndarray, tr: TrimLike) -> NetworkSet:
    centre = np.array([tr.flight_path_angle_rad, tr.pitch_angle_rad, 0.0])
    half = np.array([math.radians(cfg.flight_path_angle_range_deg), math.radians(cfg.pitch_angle_range_deg),
                     math.radians(cfg.pitch_rate_range_deg_s)])
    centres: dict[str, np.ndarray] = {}
    for k, name in enumerate(NETWORK_NAMES):
        net = getattr(cfg, name)
        d = NETWORK_DIMS[name]
        if cfg.centres == "sobol":
            centres[name] = sobol_centres(net.nodes, d, cfg.centre_seed + k)
        elif cfg.centres == "grid":
            centres[name] = grid_centres(net.nodes, d)
        else:
            centres[name] = diagonal_centres(net.nodes, d)
        centres[name] = np.ascontiguousarray(centres[name], dtype=np.float64)

    if cfg.initial_weights == "zero":
        weights = {n: np.zeros(getattr(cfg, n).nodes) for n in NETWORK_NAMES}
        return NetworkSet(centres, weights, dict.fromkeys(NETWORK_NAMES, 0.0), centre, half)

    # Fit points: a scrambled Sobol set over the box, fixed seed (the fit is part of the design).
    pts = 2.0 * scrambled_sobol(cfg.fit_points, 3, seed=7) - 1.0
    x = centre + pts * half
    out = np.empty(4)
    # The trim point itself (scaled coordinates 0): the fit is made exact there.
    strict_feedback_terms(tr.flight_path_angle_rad, tr.pitch_angle_rad, 0.0, tr.velocity_ft_s, tr.altitude_ft,
                          tr.throttle, nominal_p, out)
    f1, g1, f3, g3 = out
    exact = {"gf1": f1 / g1, "g1": 1.0 / g1, "gf3": f3 / g3, "g3": 1.0 / g3}
    targets = {n: np.empty(len(x)) for n in NETWORK_NAMES}
    for i, (x1, x2, x3) in enumerate(x):
        strict_feedback_terms(x1, x2, x3, tr.velocity_ft_s, tr.altitude_ft, tr.throttle, nominal_p, out)
        f1, g1, f3, g3 = out
        targets["gf1"][i] = f1 / g1
        targets["g1"][i] = 1.0 / g1
        targets["gf3"][i] = f3 / g3
        targets["g3"][i] = 1.0 / g3
    weights, fit = {}, {}
    for name in NETWORK_NAMES:
        net = getattr(cfg, name)
        s = pts[:, : NETWORK_DIMS[name]]
        w, rms = least_squares_weights(centres[name], net.width, s, targets[name],
                                       s_exact=np.zeros(NETWORK_DIMS[name]), target_exact=exact[name])
        scale = float(np.sqrt(np.mean(targets[name] ** 2))) or 1.0
        weights[name] = w
        fit[name] = rms / scale
    return NetworkSet(centres, weights, fit, centre, half)

