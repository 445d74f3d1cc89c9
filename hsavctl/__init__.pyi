# Type stub of hsavctl's lazy namespace (hsavctl/__init__.py imports these names on first use),
# so that editors and type checkers see them. tests/test_docs_api.py checks it against __all__.
from hsavctl.analysis.closed_loop import (
    ClosedLoopModel as ClosedLoopModel,
    linearize_closed_loop as linearize_closed_loop,
)
from hsavctl.analysis.grid_run import EnvelopeResult as EnvelopeResult, envelope as envelope
from hsavctl.analysis.linear import LinearModel as LinearModel, linearize as linearize
from hsavctl.api import (
    load_scenario as load_scenario,
    open_run as open_run,
    open_sweep as open_sweep,
    run_sweep as run_sweep,
    run_to_folder as run_to_folder,
    scenario_from_dict as scenario_from_dict,
    simulate as simulate,
    trim as trim,
    vehicle_of as vehicle_of,
    write_run as write_run,
)
from hsavctl.config.schema import Scenario as Scenario
from hsavctl.errors import (
    HsavError as HsavError,
    InputError as InputError,
    MissingExtraError as MissingExtraError,
    OutputError as OutputError,
    RunFolderError as RunFolderError,
    ScenarioError as ScenarioError,
    TrimError as TrimError,
)
from hsavctl.falsification import falsify as falsify
from hsavctl.falsification.run import FalsifyOutcome as FalsifyOutcome
from hsavctl.numba_cache import cache_root as cache_root
from hsavctl.results import Run as Run, RunStatus as RunStatus
from hsavctl.sweep.folder import PassRate as PassRate
from hsavctl.sweep.results import SweepResults as SweepResults
from hsavctl.tuning import tune as tune
from hsavctl.tuning.run import TuneOutcome as TuneOutcome
from hsavctl.vehicle.params import Vehicle as Vehicle
from hsavctl.vehicle.trim import Trim as Trim

__version__: str
__all__: list[str]
