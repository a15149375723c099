"""Up-front estimates of a run's time and memory, so that an impossible run is refused at once."""

from __future__ import annotations

from .._machine import available_memory_bytes, usable_cores

__all__ = ["SECONDS_PER_SCENARIO_STEP", "available_memory_bytes", "estimate_run"]

SECONDS_PER_SCENARIO_STEP = 1.5e-7
"""Conservative cost of one RK4 step of one scenario on one core [s] (``make bench`` measures
about a third of it for the paper's loop)."""


def estimate_run(n_scenarios: int, n_steps: int, n_recorded: int) -> tuple[float, float]:
    """``(seconds, bytes)`` a batch needs: integration on all cores, records in memory.

    Parameters
    ----------
    n_scenarios : int
    n_steps : int
        Steps per scenario.
    n_recorded : int
        Recorded values per scenario (channels x samples).
    """
    cores = usable_cores()
    seconds = float(n_scenarios) * float(n_steps) * SECONDS_PER_SCENARIO_STEP / cores
    return seconds, 8.0 * float(n_scenarios) * float(n_recorded)
