"""Wall-clock timing shared by the benchmarks: the median of repeated calls and the last result."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeats=3):
    """(median seconds of `repeats` calls of fn(), the last call's result)."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def first_and_median_time(fn, repeats=3):
    """(seconds of the first call, median seconds of `repeats` calls after it, the last call's result):
    the first call of a view pays cold caches and, first in a process, one-time imports and page faults."""
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    med, out = median_time(fn, repeats)
    return first, med, out
