"""The exhaustive search with and without sleep sets: states, edges taken, seconds, states/s,
and the memory a search holds per state.

Both searches merge states equal up to agent names and build the same whole graph (the test
command checks it); sleep sets take fewer edges and read the rest off commuting squares.
Each case is searched twice: once timed (wall clock, and the process's CPU time: the
machine may be shared, and CPU seconds are what a search costs), once under ``tracemalloc``
for its peak memory (the traced peak, less what was traced before, over the states: every
byte the search holds, saved states, visited set and graph included).

Run: .venv/bin/python -m benchmarks verify_search   (or benchmarks/verify_search.py [--quick])
Back to back against an older checkout: PYTHONPATH=OLD .venv/bin/python benchmarks/verify_search.py
(the script reads only ``pattern_case`` and ``explore``).
"""

from __future__ import annotations

import gc
import sys
import time
import tracemalloc
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from model.protocol.state import Formation
from model.verify.cases import pattern_case
from model.verify.explore import explore


def peak_bytes(case: object, reduced: bool) -> int:
    """The traced peak memory of one search, less what was traced before it."""
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    explore(case, reduced=reduced)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak - base


def main() -> None:
    """Print one line per case and search."""
    quick = "--quick" in sys.argv[1:]
    cases = [pattern_case(Formation.COLUMN, 2, ("leader", "leader"), Formation.LINE)]
    if not quick:
        cases += [
            pattern_case(Formation.LINE, 2, ("leader", "R1", "R1")),
            pattern_case(Formation.WEDGE, 3, ("leader", "L1", "R1")),
        ]
    print(
        f"{'case':<38} {'search':<6} {'states':>7} {'edges':>7} {'taken':>7} {'s':>7} "
        f"{'st/s':>6} {'cpu s':>7} {'st/cpu-s':>8} {'B/state':>8}"
    )
    for case in cases:
        for reduced in (False, True):
            start = time.process_time()
            r = explore(case, reduced=reduced)
            cpu = time.process_time() - start
            memory = peak_bytes(case, reduced) / r.states
            print(
                f"{case.name():<38} {'sleep' if reduced else 'plain':<6} {r.states:>7} "
                f"{r.transitions:>7} {r.executed:>7} {r.seconds:>7.2f} "
                f"{r.states / r.seconds:>6.0f} {cpu:>7.2f} {r.states / cpu:>8.0f} "
                f"{memory:>8.0f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
