"""Measured message counts of a join, a balance and each switch at n = 8, 64, 512.

Run: .venv/bin/python benchmarks/message_counts.py [--quick] [N ...]
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from model import FormationModel, invariants

SWITCHES = [
    ("wedge", "line"),
    ("line", "wedge"),
    ("wedge", "column"),
    ("line", "column"),
    ("column", "wedge"),
    ("column", "line"),
]


def sequential(n: int, formation: str, policy: str) -> FormationModel:
    """Joins one at a time: each arrival waits for the waves of the one before."""
    return FormationModel(
        n_agents=n,
        formation=formation,
        arrival=policy,
        arrival_interval=1.0,
        sequential=True,
        rng=0,
    )


def main(sizes: list[int] | None = None) -> None:
    """Print one table of measured counts per size (default: the command line's, or 8, 64, 512)."""
    if sizes is None:
        args = sys.argv[1:]
        sizes = [int(a) for a in args if not a.startswith("-")]
        sizes = sizes or ([8, 64] if "--quick" in args else [8, 64, 512])
    for n in sizes:
        t0 = time.perf_counter()
        print(f"## n = {n}")
        for formation in ("wedge", "line", "column"):
            for policy in ("random", "right_end", "leader"):
                model = sequential(n, formation, policy)
                snap = model.run_to_rest()
                assert not invariants.violations(snap)
                joins = snap["joins"]
                last = joins[-1] if joins else None
                balances = Counter()
                by_cause = model.network.by_cause
                bal = [by_cause[("balance", b)] for b in range(model.balance_maneuvers)]
                balances.update(bal)
                print(
                    f"{formation:6} {policy:9} joins {len(joins):4}  messages/join mean "
                    f"{sum(j['messages'] for j in joins) / max(len(joins), 1):8.1f}  last join "
                    f"(m={last['size_before'] if last else 0}) {last['messages'] if last else 0:5}"
                    f"  balances {len(bal):4} messages/balance mean "
                    f"{(sum(bal) / len(bal)) if bal else 0:7.1f}  "
                    f"total {snap['metrics']['messages_total']}"
                )
        for source, target in SWITCHES:
            model = sequential(n, source, "random")
            model.run_to_rest()
            model.order_switch(target)
            snap = model.run_to_rest()
            assert not invariants.violations(snap)
            cost = model.network.by_cause[("switch", 0)]
            t = snap["metrics"]["time_to_rest"]
            print(
                f"switch {source:6} -> {target:6} messages {cost:6}  "
                f"({cost / (n - 1):.2f} per follower)  rest at t={t}"
            )
        print(f"(measured in {time.perf_counter() - t0:.1f} s)\n")


if __name__ == "__main__":
    main()
