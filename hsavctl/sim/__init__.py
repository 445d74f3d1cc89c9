"""Closed-loop simulation: the compiled core and the driver that builds its arrays."""
