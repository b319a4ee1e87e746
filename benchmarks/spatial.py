"""Measured figures of the spatial mode: the section 4.1 wedge and the obstacle scenario.

Run: .venv/bin/python benchmarks/spatial.py [SEEDS]   (default 100)
"""

from __future__ import annotations

import statistics
import sys
import time
from collections import Counter
from pathlib import Path

from model import FormationModel, invariants

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def summary(name: str, seeds: int, **overrides: object) -> None:
    """Run a scenario for every seed and print the share valid and the spatial metrics."""
    started = time.perf_counter()
    valid, balanced, rows, met, heals, heals_valid = 0, 0, [], Counter(), 0, 0
    for seed in range(seeds):
        snap = FormationModel.from_scenario(SCENARIOS / name, rng=seed, **overrides).run_to_rest()
        valid += not invariants.violations(snap)
        heals += len(snap["heals"])
        heals_valid += sum(1 for h in snap["heals"] if h["valid"])
        m = snap["metrics"]
        balanced += m["balance_maneuvers"] >= 1
        rows.append(m)
        met.update(j["met_side"] for j in snap["joins"])
    wall = time.perf_counter() - started

    def stat(key: str) -> str:
        values = [r[key] for r in rows if r[key] is not None]
        if not values:
            return "n/a"
        return f"mean {statistics.fmean(values):.3g}, max {max(values):.3g} ({len(values)} runs)"

    label = name + "".join(f" {k}={v}" for k, v in overrides.items())
    print(f"{label}: {seeds} seeds, {wall:.1f} s")
    print(f"  at rest and valid      {valid}/{seeds}")
    print(f"  heals valid            {heals_valid}/{heals} heals")
    print(f"  >= 1 balance maneuver  {balanced}/{seeds}; balances {stat('balance_maneuvers')}")
    print(f"  time to rest           {stat('time_to_rest')}")
    print(f"  messages_total         {stat('messages_total')}")
    print(f"  beacons                {stat('beacons')}")
    print(f"  avoidance_episodes     {stat('avoidance_episodes')}")
    print(f"  recovery_error_max (d) {stat('recovery_error_max')}")
    print(f"  lost_to_timeout        {stat('lost_to_timeout')}")
    print(f"  rejoin_time            {stat('rejoin_time')}")
    total = sum(met.values())
    shares = ", ".join(f"{k} {v / total:.0%}" for k, v in sorted(met.items()))
    print(f"  member met             {shares} of {total} joins")


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    summary("spatial-wedge-11.json", n)
    summary("obstacle.json", n)
    summary("obstacle.json", n, recovery_timeout=10.0)
    # the timeout's heals at other latencies and with timed moves (issue 13.1)
    summary("obstacle.json", n, recovery_timeout=10.0, latency=0.3)
    summary("obstacle.json", n, recovery_timeout=10.0, latency_model="uniform")
    summary("obstacle.json", n, recovery_timeout=10.0, latency=0.3, latency_model="exponential")
    summary("obstacle.json", n, recovery_timeout=10.0, timed_moves=True)
