"""The command-line interface: one module per command, each a thin wrapper over library code."""
