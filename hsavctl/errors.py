"""Domain errors. Library code raises these; the CLI turns them into a message and an exit code."""


class HsavError(Exception):
    """Base of hsavctl's errors; ``exit_code`` is what the CLI exits with."""

    exit_code = 1


class InputError(HsavError):
    """Invalid input (scenario, sweep or vehicle file, option): exit code 2, nothing written."""

    exit_code = 2
