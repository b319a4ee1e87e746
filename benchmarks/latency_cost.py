"""A run's cost against its latency: the same run slowed down from latency 1 to 10^6 (and 10^9).

Eleven agents arrive every 20 latencies (the thesis's scenario, stretched in time), so every
run sends the same messages whatever the latency, over 200 to 2*10^11 time units. Idle ticks
are skipped (docs/protocol.md section 3), so the cost stays flat: the step ticks run and the
CPU time do not grow with simulated time. A second table puts the wave engine's fallback
(overlapping joins at latency 2*10^4) beside the per-message engine, measured back to back.

Run: .venv/bin/python -m benchmarks latency_cost   (or benchmarks/latency_cost.py [--quick])
"""

from __future__ import annotations

import statistics
import sys
import time

from model import FormationModel

LATENCIES = (1.0, 10.0, 1e2, 1e3, 1e4, 1e5, 1e6, 1e9)
REPEATS = 5


def cost(repeats: int, **params: object) -> tuple[FormationModel, float, float]:
    """The last model and the median wall and CPU seconds of ``repeats`` runs to rest."""
    walls, cpus = [], []
    for _ in range(repeats):
        model = FormationModel(rng=0, **params)
        wall, cpu = time.perf_counter(), time.process_time()
        model.run_to_rest()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return model, statistics.median(walls), statistics.median(cpus)


def main() -> None:
    """Print one row per latency, then the wave engine's fallback beside the messages engine."""
    repeats = 2 if "--quick" in sys.argv[1:] else REPEATS
    print(f"## the same 11-agent run at every latency (median of {repeats})")
    print("| latency | time to rest | Mesa steps | ticks run | messages | wall ms | cpu ms |")
    print("|---|---|---|---|---|---|---|")
    for latency in LATENCIES:
        model, wall, cpu = cost(
            repeats, n_agents=11, latency=latency, arrival_interval=20.0 * latency
        )
        print(
            f"| {latency:g} | {model.time_to_rest:.6g} | {model.steps:,} | "
            f"{model.event_loop.ticks_run:,} | {model.network.total} | {1e3 * wall:.2f} | "
            f"{1e3 * cpu:.2f} |",
            flush=True,
        )
    print(f"\n## overlapping joins at latency 2e4: every join falls back (median of {repeats})")
    print("| engine | n | fallbacks | ticks run | wall ms | cpu ms |")
    print("|---|---|---|---|---|---|")
    for n in (11, 150):
        for engine in ("messages", "waves", "messages", "waves"):  # back to back, twice
            params = {"n_agents": n, "latency": 2e4, "arrival_interval": 0.5, "engine": engine}
            model, wall, cpu = cost(repeats, **params)
            fallbacks = "—" if model.engine.name != "waves" else model.engine.fallbacks
            print(
                f"| {engine} | {n} | {fallbacks} | {model.event_loop.ticks_run:,} | "
                f"{1e3 * wall:.2f} | {1e3 * cpu:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
