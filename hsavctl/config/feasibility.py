"""Settings that cannot finish, or cannot fit in memory, refused when a scenario is validated
(exit 2) instead of running for hours or dying of a MemoryError:

* a fixed-step (rk4) run of more steps than its step budget (:func:`max_steps`);
* a command sinusoid faster than the time series can show (above the Nyquist frequency
  ``pi * output_rate_hz`` in rad/s);
* a run whose time series and sensor-noise samples need more memory than this machine has
  (:func:`memory_budget_bytes`).
"""

from __future__ import annotations

import math
import os

__all__ = ["STEPS_PER_SECOND", "STEPS_BASE", "max_steps", "memory_budget_bytes", "estimate_run_bytes", "check_feasible"]

STEPS_PER_SECOND, STEPS_BASE = 100_000, 100_000
"""The default step budget: far above a sane run (~150 accepted steps per simulated second at the
default tolerance, 100 per second of rk4 at the default step)."""


def max_steps(sim) -> int:
    """The step budget of a run: ``simulation.max_steps``, or the default for its duration."""
    return sim.max_steps if sim.max_steps is not None else int(STEPS_PER_SECOND * sim.duration_s + STEPS_BASE)

_COLUMN_BYTES = 64 * 8 * 3  # at most 64 float64 columns per row, held about three times (core, table, file)
_NOISE_BYTES = 5 * 8 * 2    # five measured states per noise sample, drawn and scaled


def memory_budget_bytes() -> int:
    """Half of this machine's physical memory (8 GiB where it cannot be read)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


def estimate_run_bytes(scenario) -> int:
    """Memory a run allocates for its output rows and its sensor-noise samples [bytes]."""
    sim, sens = scenario.simulation, scenario.sensors
    rows = sim.duration_s * sim.output_rate_hz + 1
    samples = sim.duration_s * sens.sample_rate_hz + 1 if sens.noise.any() else 0
    return int(rows * _COLUMN_BYTES + samples * _NOISE_BYTES)


def gib(n: float) -> str:
    """``n`` bytes as GiB with one decimal, as the memory refusals say it."""
    return f"{n / 2**30:.1f} GiB"


def check_feasible(scenario) -> None:
    """Raise ValueError (a validation error of the scenario) for settings that cannot finish or fit."""
    sim = scenario.simulation
    if sim.integrator == "rk4" and sim.duration_s / sim.step_s > max_steps(sim):
        raise ValueError(f"simulation.step_s: {sim.duration_s / sim.step_s:.3g} fixed steps (duration_s / step_s) "
                         f"exceed the step budget simulation.max_steps ({max_steps(sim):.3g}): raise step_s")
    nyquist_rad_s = math.pi * sim.output_rate_hz
    for axis in ("altitude_profile", "velocity_profile"):
        for i, sine in enumerate(getattr(scenario.commands, axis).sinusoids):
            if sine.frequency_rad_s > nyquist_rad_s:
                raise ValueError(f"commands.{axis}.sinusoids.{i}.frequency_rad_s: {sine.frequency_rad_s:g} rad/s is "
                                 f"faster than the output rate can show (at most pi x simulation.output_rate_hz = "
                                 f"{nyquist_rad_s:g} rad/s)")
    need, budget = estimate_run_bytes(scenario), memory_budget_bytes()
    if need > budget:
        raise ValueError(f"the run needs about {gib(need)} of memory (output rows, sensor-noise samples), more than "
                         f"the {gib(budget)} it may use; lower simulation.duration_s, simulation.output_rate_hz "
                         "or sensors.sample_rate_hz")
