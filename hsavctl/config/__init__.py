"""Scenario files: the pydantic schema, YAML loading with line numbers, and overrides."""
