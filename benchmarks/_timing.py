"""Timing shared by the benchmarks: contenders run in turn so that machine load hits them alike."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence


def interleaved(contenders: dict[str, Callable], rounds: int) -> dict[str, tuple[float, object]]:
    """Median wall time [s] and last output of each contender, run in turn ``rounds`` times, so
    that the load of a shared machine hits every contender alike."""
    times: dict[str, list[float]] = {name: [] for name in contenders}
    outputs: dict[str, object] = {}
    for _ in range(rounds):
        for name, fn in contenders.items():
            t = time.perf_counter()
            outputs[name] = fn()
            times[name].append(time.perf_counter() - t)
    return {name: (statistics.median(times[name]), outputs[name]) for name in contenders}


def interleaved_medians(funcs: Sequence[Callable], repeats: int) -> list[float]:
    """:func:`interleaved` for a list of functions: their median wall times [s]."""
    timed = interleaved({str(j): f for j, f in enumerate(funcs)}, repeats)
    return [timed[str(j)][0] for j in range(len(funcs))]
