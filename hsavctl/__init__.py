"""hsavctl: simulate and study the DSC + RBF-network controller of a generic hypersonic vehicle.

The public API (see docs/api.md)::

    import hsavctl
    scenario = hsavctl.load_scenario("scenarios/fig1-altitude-step.yaml", {"controller.altitude.k1": 5})
    run = hsavctl.simulate(scenario)            # a Run: status, metrics, columns, units, to_pandas()
    folder = hsavctl.write_run(run, "results")  # what `hsavctl run --out results` writes
    sweep = hsavctl.run_sweep("scenarios/sweeps/fig1-monte-carlo.yaml", "results")
    sweep.pass_rate()                           # with its Wilson 95 % interval

The names below are imported on first use (module ``__getattr__``), so that ``import hsavctl`` stays
light: numba, rerun, pyarrow and dask load only when a function needs them.
"""

from hsavctl.numba_cache import cache_root, set_numba_cache_dir as _set_numba_cache_dir

__version__ = "0.1.0"

import logging as _logging

# The application configures the rest (hsavctl/logs.py).
_logging.getLogger("hsavctl").addHandler(_logging.NullHandler())

_set_numba_cache_dir(__version__)  # before numba is imported: see hsavctl/numba_cache.py


_EXPORTS = {
    "load_scenario": "hsavctl.api", "scenario_from_dict": "hsavctl.api", "trim": "hsavctl.api",
    "simulate": "hsavctl.api", "write_run": "hsavctl.api", "run_to_folder": "hsavctl.api", "open_run": "hsavctl.api",
    "run_sweep": "hsavctl.api", "open_sweep": "hsavctl.api", "vehicle_of": "hsavctl.api",
    "Run": "hsavctl.results", "RunStatus": "hsavctl.results",
    "SweepResults": "hsavctl.sweep.results", "PassRate": "hsavctl.sweep.folder",
    "Scenario": "hsavctl.config.schema", "Vehicle": "hsavctl.vehicle.params", "Trim": "hsavctl.vehicle.trim",
    "HsavError": "hsavctl.errors", "InputError": "hsavctl.errors", "ScenarioError": "hsavctl.errors",
    "TrimError": "hsavctl.errors", "RunFolderError": "hsavctl.errors", "MissingExtraError": "hsavctl.errors",
    "OutputError": "hsavctl.errors",
    "linearize": "hsavctl.analysis", "LinearModel": "hsavctl.analysis",
    "linearize_closed_loop": "hsavctl.analysis", "ClosedLoopModel": "hsavctl.analysis",
    "envelope": "hsavctl.analysis", "EnvelopeResult": "hsavctl.analysis",
    "tune": "hsavctl.tuning", "TuneOutcome": "hsavctl.tuning.run",
    "falsify": "hsavctl.falsification", "FalsifyOutcome": "hsavctl.falsification.run",
}
# Static tools read the names from __init__.pyi (tests/test_docs_api.py checks that it lists these).
__all__ = ["__version__", "cache_root", *_EXPORTS]  # noqa: PLE0604


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hsavctl' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
