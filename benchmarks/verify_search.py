"""The exhaustive search with and without sleep sets: states, edges taken, seconds, states/s.

Both searches merge states equal up to agent names and build the same whole graph (the test
command checks it); sleep sets take fewer edges and read the rest off commuting squares.

Run: .venv/bin/python -m benchmarks verify_search   (or benchmarks/verify_search.py [--quick])
"""

from __future__ import annotations

import sys
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from model.protocol.state import Formation
from model.verify.cases import pattern_case
from model.verify.explore import explore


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
        f"{'case':<34} {'search':<10} {'states':>7} {'edges':>7} {'taken':>7} {'s':>7} {'st/s':>6}"
    )
    for case in cases:
        for reduced in (False, True):
            r = explore(case, reduced=reduced)
            print(
                f"{case.name():<34} {'sleep' if reduced else 'plain':<10} {r.states:>7} "
                f"{r.transitions:>7} {r.executed:>7} {r.seconds:>7.2f} "
                f"{r.states / r.seconds:>6.0f}"
            )


if __name__ == "__main__":
    main()
