"""What a fault costs by what it strikes in the middle of: rest, a join, a balance, a switch.

Run: .venv/bin/python benchmarks/fault_costs.py [--quick]

n agents arrive every 0.5 time units at random members of a wedge (joins and balances
overlap), a switch to a line is ordered half-way through; one member fails at a time drawn
uniformly over the assembly (``fail_at="assembly"``), or once all is at rest (``"rest"``). Each
run is compared with the same seed's run without the fault: the extra messages are all the
fault cost (heal, dissolve and rejoin messages, and the balances they bring).
"""

from __future__ import annotations

import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from model import FormationModel, invariants


def run(n: int, seed: int, fail_at: str | None, target: str) -> dict:
    """One run's snapshot (no fault when fail_at is None)."""
    return FormationModel(
        n_agents=n,
        arrival="random",
        arrival_interval=0.5,
        formation="wedge",
        switches=[f"line@{n * 0.25:g}"],
        latency_model="uniform",
        failures=0 if fail_at is None else 1,
        fail_at=fail_at or "rest",
        fail_target=target,
        rng=seed,
    ).run_to_rest()


def measure(n: int, seeds: int) -> dict[str, list[dict]]:
    """Per class of what was in flight, one row per faulty run."""
    rows: dict[str, list[dict]] = defaultdict(list)
    for seed in range(seeds):
        base = run(n, seed, None, "random")["metrics"]["messages_total"]
        for fail_at in ("assembly", "rest"):
            for target in ("random", "leader"):
                snap = run(n, seed, fail_at, target)
                (heal,) = snap["heals"]
                m = snap["metrics"]
                during = "rest" if heal["during"] == "rest" else heal["during"].split("+")[-1]
                if "switch" in heal["during"]:
                    during = "switch"
                elif "balance" in heal["during"]:
                    during = "balance"
                rows[f"{target}, {during}"].append(
                    {
                        "valid": not invariants.violations(snap),
                        "local": heal["repair"] == "heal",
                        "time": heal["heal_time"],
                        "heal": heal["messages"],
                        "rejoin": m["rejoin_messages"],
                        "extra": m["messages_total"] - base,
                    }
                )
    return rows


def main() -> None:
    """Print the cost table for n = 16 and 64."""
    quick = "--quick" in sys.argv
    for n, seeds in ((16, 8), (64, 3)) if quick else ((16, 100), (64, 30)):
        t0 = time.perf_counter()
        rows = measure(n, seeds)
        print(f"\nfault costs, n = {n}, {seeds} seeds ({time.perf_counter() - t0:.1f} s)")
        print(
            f"{'target, struck during':<24} {'runs':>5} {'valid':>6} {'local':>6} "
            f"{'time med':>9} {'time p90':>9} {'heal msgs':>10} {'rejoin':>8} {'extra med':>10}"
        )
        for key in sorted(rows):
            r = rows[key]
            times = sorted(x["time"] for x in r)
            p90 = times[min(len(times) - 1, int(0.9 * len(times)))]
            print(
                f"{key:<24} {len(r):>5} {sum(x['valid'] for x in r):>6} "
                f"{sum(x['local'] for x in r):>6} {statistics.median(times):>9.1f} {p90:>9.1f} "
                f"{statistics.mean(x['heal'] for x in r):>10.1f} "
                f"{statistics.mean(x['rejoin'] for x in r):>8.1f} "
                f"{statistics.median(x['extra'] for x in r):>10.0f}"
            )


if __name__ == "__main__":
    main()
