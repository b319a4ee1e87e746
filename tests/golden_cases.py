"""Golden record of ~40 varied runs: the message path must reproduce them bit for bit.

Run `.venv/bin/python tests/golden_cases.py --record` to (re)write tests/golden/golden.json;
tests/test_golden.py compares the current code against it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from model import FormationModel
from tests.helpers import random_events

GOLDEN = Path(__file__).with_name("golden") / "golden.json"
#: The recorded cases' own order (not model.FORMATIONS'): the record must not drift if that
#: order ever changes.
FORMATIONS = ("wedge", "line", "column")
POLICIES = ("random", "leader", "left_end", "right_end", "alternate_ends")
LATENCIES = ("constant", "uniform", "exponential")


def cases() -> dict[str, dict[str, Any]]:
    """Name -> FormationModel keywords (plus 'then': follow-up orders, 'by_steps': step-driven)."""
    out: dict[str, dict[str, Any]] = {}
    for i, formation in enumerate(FORMATIONS):
        for j, policy in enumerate(POLICIES):
            out[f"seq-{formation}-{policy}"] = dict(
                n_agents=14 + i + j,
                formation=formation,
                arrival=policy,
                arrival_interval=1.0 + j % 2,
                sequential=True,
                latency_model=LATENCIES[(i + j) % 3],
                rng=i * 10 + j,
            )
    for k, (formation, interval) in enumerate(
        [("wedge", 0.0), ("line", 0.0), ("column", 0.0), ("wedge", 0.5), ("line", 3.0)]
    ):
        out[f"concurrent-{formation}-{interval}"] = dict(
            n_agents=18,
            formation=formation,
            arrival=POLICIES[k],
            arrival_interval=interval,
            latency_model=LATENCIES[k % 3],
            rng=100 + k,
        )
    switch_scripts = [
        ["line@40", "wedge@90"],
        ["column@30", "line@80"],
        ["column@25", "wedge@60", "line@100"],
        ["line@15"],
    ]
    for k, switches in enumerate(switch_scripts):
        out[f"switches-{k}"] = dict(
            n_agents=16,
            formation="wedge",
            arrival=POLICIES[k],
            arrival_interval=2.0,
            switches=switches,
            latency_model=LATENCIES[k % 3],
            rng=200 + k,
        )
    for k, latency_model in enumerate(LATENCIES):
        out[f"timed-{latency_model}"] = dict(
            n_agents=12,
            formation=FORMATIONS[k],
            arrival="random",
            arrival_interval=4.0,
            formation_velocity=0.5,
            timed_moves=True,
            switches=["line@60"] if k != 1 else ["wedge@60"],
            latency=0.7,
            latency_model=latency_model,
            rng=300 + k,
        )
    out["velocity-untimed"] = dict(
        n_agents=12, formation_velocity=0.25, arrival_interval=1.5, rng=310
    )
    for seed in range(8):
        formation, events, _ = random_events(
            seed, min_events=5, max_events=25, switch_chance=0.12, max_index=6
        )
        out[f"events-{seed}"] = dict(
            formation=formation,
            events=events,
            latency_model=LATENCIES[seed % 3],
            latency=0.5 + 0.25 * (seed % 3),
            rng=400 + seed,
        )
    out["then-switch-arrive"] = dict(
        n_agents=10, formation="wedge", rng=500, then=["switch:column", "arrive:right_end"]
    )
    out["then-arrive-switch"] = dict(
        n_agents=9,
        formation="line",
        sequential=True,
        arrival_interval=1.0,
        rng=501,
        then=["arrive:leader", "switch:wedge"],
    )
    out["by-steps"] = dict(
        n_agents=13, formation="wedge", arrival_interval=0.7, rng=502, by_steps=True
    )
    out["trace"] = dict(
        n_agents=8,
        formation="column",
        arrival_interval=0.0,
        trace=True,
        latency_model="uniform",
        rng=503,
    )
    out["big-concurrent"] = dict(
        n_agents=48, arrival_interval=0.0, latency_model="exponential", rng=600
    )
    out["big-sequential"] = dict(
        n_agents=64, sequential=True, arrival_interval=1.0, latency_model="uniform", rng=601
    )
    out["fractional-advances"] = dict(
        n_agents=15, arrival_interval=0.35, latency_model="uniform", rng=602, fractional=True
    )
    out["spatial-wedge"] = dict(mode="spatial", n_agents=9, formation_velocity=0.1, rng=700)
    out["spatial-obstacle"] = dict(
        mode="spatial",
        n_agents=7,
        formation_velocity=0.1,
        obstacles=[{"circle": [0.5, 8.0, 1.5]}],
        recovery_timeout=8.0,
        rng=701,
    )
    out["failures-random"] = dict(n_agents=14, failures=2, leaves=1, rng=702)
    out["failures-leader-loss"] = dict(
        n_agents=12, failures=2, fail_target="leader", loss=0.05, rng=703
    )
    out["loss-switches"] = dict(
        n_agents=12,
        loss=0.03,
        switches=["column@60", "wedge@120"],
        latency_model="uniform",
        rng=704,
    )
    return out


def record(params: dict[str, Any]) -> dict[str, Any]:
    """Everything observable about one run, JSON-normalised."""
    kwargs = {k: v for k, v in params.items() if k not in ("then", "by_steps", "fractional")}
    model = FormationModel(**kwargs)
    snapshots = []
    if params.get("fractional"):
        model.run_until(0.5)
        for _ in range(3):
            model.step()
        model.run_for(2.3)
        model.run_until(7.75)
        snapshots.append(model.snapshot())
    if params.get("by_steps"):
        while model.running and model.steps < 100_000:
            model.step()
        snapshots.append(model.snapshot())
    else:
        snapshots.append(model.run_to_rest())
    for order in params.get("then", []):
        kind, arg = order.split(":")
        if kind == "switch":
            model.order_switch(arg)
        else:
            model.arrive_now(arg)
        snapshots.append(model.run_to_rest())
    net = model.network
    result = {
        "snapshots": snapshots,
        "by_signal": dict(sorted(net.by_signal.items())),
        "by_cause": sorted([k[0], k[1], v] for k, v in net.by_cause.items()),
        "received": sorted([k, v] for k, v in net.received.items()),
        "fired": dict(sorted(model.controller.fired.items())),
        "total": net.total,
        "last_delivery": net.last_delivery,
        "steps": model.steps,
        "time": model.time,
        "collected": model.datacollector.model_vars,
        "trace": net.trace,
    }
    return json.loads(json.dumps(result))


def record_all() -> dict[str, Any]:
    """The record of every case."""
    return {name: record(params) for name, params in cases().items()}


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        sys.exit("usage: tests/golden_cases.py --record")
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(json.dumps(record_all(), sort_keys=True, separators=(",", ":")) + "\n")
    print(f"recorded {len(cases())} cases in {GOLDEN}")
