"""hsavctl/numba_options.py compares and hashes numba's compile options exactly as numba does."""

from __future__ import annotations

from numba.core.compiler import Flags
from numba.core.targetconfig import TargetConfig

from hsavctl import numba_options


def _flags(**set_options) -> Flags:
    f = Flags()
    for name, value in set_options.items():
        setattr(f, name, value)
    return f


CASES = [
    ({}, {}),
    ({"nrt": True}, {"nrt": True}),
    ({"nrt": True}, {}),  # set on one side, unset (default False) on the other: unequal
    ({"nrt": False}, {}),  # set to its default on one side: equal
    ({"error_model": "numpy"}, {"error_model": "python"}),
    ({"error_model": "numpy", "no_cpython_wrapper": True}, {"error_model": "numpy", "no_cpython_wrapper": True}),
    ({"error_model": "numpy", "no_cpython_wrapper": True}, {"error_model": "numpy"}),
    ({"fastmath": {"reassoc", "contract"}}, {"fastmath": {"contract", "reassoc"}}),
    ({"fastmath": {"reassoc", "contract"}}, {"fastmath": {"contract"}}),
    ({"fastmath": False}, {}),
]


def test_equal_and_hash_are_numbas_own():
    assert numba_options._installed
    for left, right in CASES:
        a, b = _flags(**left), _flags(**right)
        expected = TargetConfig._numba_eq(a, b)
        assert (a == b) is expected and (b == a) is expected and (a != b) is (not expected), (left, right)
        assert hash(a) == TargetConfig._numba_hash(a) == hash(b)
    assert [TargetConfig._numba_eq(_flags(**x), _flags(**y)) for x, y in CASES] == [
        True, True, False, True, False, True, False, True, False, True]
    assert (_flags() == object()) is False  # another type: numba's answer (NotImplemented, then identity)
