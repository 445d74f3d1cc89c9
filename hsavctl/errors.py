"""Domain errors, all under :class:`HsavError`. Library code raises these; the CLI turns them into
a one-line message on stderr and the error's ``exit_code``.

* :class:`InputError` -- invalid input (exit code 2, nothing written);
* :class:`ScenarioError` -- an invalid scenario, sweep or vehicle file, with ``file:line: key:``;
* :class:`TrimError` -- no trim exists at the requested flight condition;
* :class:`RunFolderError` -- a folder that is not a complete run or sweep folder;
* :class:`OutputError` -- an output folder that cannot be written (exit code 2).

The sweep's own errors (``SweepError``, ``SweepInterrupted``) live beside the sweep loop in
:mod:`hsavctl.sweep.executors` and derive from :class:`HsavError` too.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["HsavError", "InputError", "ScenarioError", "TrimError", "RunFolderError", "OutputError",
           "MissingExtraError"]


class HsavError(Exception):
    """Base of hsavctl's errors; ``exit_code`` is what the CLI exits with."""

    exit_code = 1


class InputError(HsavError):
    """Invalid input (scenario, sweep or vehicle file, option): exit code 2, nothing written."""

    exit_code = 2


class ScenarioError(InputError):
    """An invalid scenario, vehicle or other YAML input file (exit code 2).

    ``str(error)`` is one line per problem (``<file>:<line>: <dotted.key>: <what is wrong>``).
    ``problems`` holds every problem found; the message is all of them, one line each.
    """

    def __init__(self, message: str, *, problems: Sequence[str] = ()):
        super().__init__(message)
        self.problems = list(problems) or [message]


class TrimError(HsavError, ValueError):
    """No trim exists at the requested condition; the message says why (exit code 2)."""

    exit_code = 2


class RunFolderError(InputError):
    """A folder that is not a complete run folder or sweep folder; the message says what to pass."""


class OutputError(InputError):
    """An output folder that cannot be written (a file, read-only, full): exit code 2."""


class MissingExtraError(HsavError, ImportError):
    """An optional dependency is missing; the message names the extra to install."""

    exit_code = 2


class LawError(InputError):
    """A controller law (hsavctl/law.py) that cannot be found, loaded, compiled or designed; the
    message names its file and line."""
