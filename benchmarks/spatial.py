"""Measured figures of the spatial mode: the section 4.1 wedge and the obstacle scenario,
and the scenario at scale (issue 25).

Run: .venv/bin/python benchmarks/spatial.py [SEEDS]   (default 100)
     .venv/bin/python benchmarks/spatial.py speed [N ...]   (default 200 1000: wall to rest)
     .venv/bin/python benchmarks/spatial.py table SEEDS [N ...] [-- KEY=VALUE ...]
``speed --same`` gives the run the scaled ranges and the thesis's drift explicitly (and no
keyword an older checkout lacks), so the same command with ``PYTHONPATH`` at an older checkout
times the same runs on the old code.
"""

from __future__ import annotations

import ast
import inspect
import math
import statistics
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

from batch.execute import side_meter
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


def speed(sizes: list[int], same: bool) -> None:
    """Wall and CPU time to rest of one wedge run (seed 0) per size, on this process's one core
    (CPU time is the fair figure on a machine others share)."""
    for n in sizes:
        grow = max(1.0, math.sqrt(n / 11))
        kw: dict[str, Any] = {"workspace": 20.0 * grow, "beacon_range": 30.0 * grow} if same else {}
        if same and "drift" in inspect.signature(FormationModel).parameters:
            kw["drift"] = "thesis"  # (the older code knows only the thesis's drift)
        started, cpu = time.perf_counter(), time.process_time()
        model = FormationModel(n_agents=n, mode="spatial", formation="wedge", rng=0, **kw)
        snap = model.run_to_rest()
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu
        joined = snap["metrics"]["joins"]
        print(
            f"n = {n}{' (same keywords)' if same else ''}: {wall:.1f} s wall, {cpu:.1f} s CPU "
            f"to rest {snap['at_rest']} at t = {snap['time']:.1f}, {joined} joins, "
            f"{snap['metrics']['messages_total']} messages"
        )


def table(seeds: int, sizes: list[int], shapes: tuple[str, ...], **kw: Any) -> None:
    """Issue 25's table: per n and shape, runs at rest, agents stranded, wall, and the scale
    measures (largest side difference, drift of the leader, time to rest)."""
    print(
        "| n | shape | at rest | stranded (max) | side difference max | drift (d) "
        "| time to rest | CPU per run |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for n in sizes:
        for shape in shapes:
            rest, stranded, sides, drifts, times, walls = 0, [], [], [], [], []
            for seed in range(seeds):
                started = time.process_time()
                model = FormationModel(n_agents=n, mode="spatial", formation=shape, rng=seed, **kw)
                worst = side_meter(model)
                snap = model.run_to_rest()
                walls.append(time.process_time() - started)
                rest += snap["at_rest"]
                stranded.append(snap["metrics"]["out_of_range"])
                sides.append(worst[0])
                drifts.append(model.spatial.drift())
                if snap["at_rest"]:
                    times.append(snap["metrics"]["time_to_rest"])
            when = f"{statistics.fmean(times):.0f}" if times else "n/a"
            print(
                f"| {n} | {shape} | {rest}/{seeds} | {max(stranded)} | {max(sides)} | "
                f"{statistics.fmean(drifts):.1f} | {when} | {statistics.fmean(walls):.1f} s |",
                flush=True,
            )


def overrides(args: list[str]) -> dict[str, Any]:
    """KEY=VALUE arguments as keywords (values as Python literals, else strings)."""
    out: dict[str, Any] = {}
    for arg in args:
        key, _, text = arg.partition("=")
        try:
            out[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            out[key] = text
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["speed"]:
        rest = [a for a in args[1:] if a != "--same"]
        speed([int(a) for a in rest] or [200, 1000], "--same" in args)
        sys.exit(0)
    if args[:1] == ["table"]:
        cut = args.index("--") if "--" in args else len(args)
        numbers = [int(a) for a in args[1:cut]]
        table(
            numbers[0],
            numbers[1:] or [45, 100, 200, 500, 1000],
            ("wedge", "line", "column"),
            **overrides(args[cut + 1 :]),
        )
        sys.exit(0)
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    summary("spatial-wedge-11.json", n)
    summary("obstacle.json", n)
    summary("obstacle.json", n, recovery_timeout=10.0)
    # the timeout's heals at other latencies and with timed moves (issue 13.1)
    summary("obstacle.json", n, recovery_timeout=10.0, latency=0.3)
    summary("obstacle.json", n, recovery_timeout=10.0, latency_model="uniform")
    summary("obstacle.json", n, recovery_timeout=10.0, latency=0.3, latency_model="exponential")
    summary("obstacle.json", n, recovery_timeout=10.0, timed_moves=True)
