"""Independent re-implementations of hsavctl's closed loop, for agreement tests and benchmarks.

A peer shares only design data with hsavctl (trim, network centres and initial weights, the
initial state); its right-hand side and its integrator are its own.
"""
