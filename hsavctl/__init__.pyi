# Type stub of hsavctl's lazy namespace (hsavctl/__init__.py imports these names on first use),
# so that editors and type checkers see them. tests/test_docs_api.py checks it against __all__.
from hsavctl.analysis.closed_loop import ClosedLoopModel as ClosedLoopModel
from hsavctl.analysis.closed_loop import linearize_closed_loop as linearize_closed_loop
from hsavctl.analysis.grid_run import EnvelopeResult as EnvelopeResult
from hsavctl.analysis.grid_run import envelope as envelope
from hsavctl.analysis.linear import LinearModel as LinearModel
from hsavctl.analysis.linear import linearize as linearize
from hsavctl.api import load_scenario as load_scenario
from hsavctl.api import open_run as open_run
from hsavctl.api import open_sweep as open_sweep
from hsavctl.api import run_sweep as run_sweep
from hsavctl.api import scenario_from_dict as scenario_from_dict
from hsavctl.api import simulate as simulate
from hsavctl.api import trim as trim
from hsavctl.api import vehicle_of as vehicle_of
from hsavctl.api import write_run as write_run
from hsavctl.api import run_to_folder as run_to_folder
from hsavctl.config.schema import Scenario as Scenario
from hsavctl.errors import HsavError as HsavError
from hsavctl.errors import InputError as InputError
from hsavctl.errors import MissingExtraError as MissingExtraError
from hsavctl.errors import OutputError as OutputError
from hsavctl.errors import RunFolderError as RunFolderError
from hsavctl.errors import ScenarioError as ScenarioError
from hsavctl.errors import TrimError as TrimError
from hsavctl.numba_cache import cache_root as cache_root
from hsavctl.results import Run as Run
from hsavctl.results import RunStatus as RunStatus
from hsavctl.sweep.folder import PassRate as PassRate
from hsavctl.sweep.results import SweepResults as SweepResults
from hsavctl.tuning import tune as tune
from hsavctl.tuning.run import TuneOutcome as TuneOutcome
from hsavctl.falsification import falsify as falsify
from hsavctl.falsification.run import FalsifyOutcome as FalsifyOutcome
from hsavctl.vehicle.params import Vehicle as Vehicle
from hsavctl.vehicle.trim import Trim as Trim

__version__: str
__all__: list[str]
