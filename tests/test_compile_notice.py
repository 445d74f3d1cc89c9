"""The first run compiles the core and says so on stderr, once; a run that loads the cache says
nothing. The runs are tests/conftest.py's cold-cache fixture's."""

from __future__ import annotations

import pytest

from hsavctl.compile_notice import MESSAGE

pytestmark = pytest.mark.compile


def test_compiling_is_said_once_and_only_when_it_happens(cold_cache):
    assert cold_cache.cli.returncode == 0, cold_cache.cli.stderr
    assert cold_cache.cli.stderr.count(MESSAGE) == 1, cold_cache.cli.stderr
    assert cold_cache.first_stderr.count(MESSAGE) == 1, cold_cache.first_stderr  # the other kinds and parts
    assert MESSAGE not in cold_cache.cached_stderr
    assert cold_cache.warm_cli.returncode == 0, cold_cache.warm_cli.stderr
    assert cold_cache.warm_cli.stderr == ""
