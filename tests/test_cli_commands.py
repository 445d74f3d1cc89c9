"""Every command module of hsavctl/cli/main.py is imported and registered: a lost module fails
the import of the application (and so the suite), never a quietly missing command."""

from __future__ import annotations

from typer.main import get_command

from hsavctl.cli.main import COMMAND_MODULES, app


def test_every_command_module_is_a_registered_command():
    commands = get_command(app).commands
    assert set(COMMAND_MODULES) <= set(commands)
    assert all(commands[name].help for name in COMMAND_MODULES)
