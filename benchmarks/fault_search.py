"""A random search for runs that hang, crash or come to rest broken, with faults at any moment.

Run: .venv/bin/python benchmarks/fault_search.py [--quick] [--runs N] [--start S] [--workers W]
                                                 [--out FILE]

Each seed draws one scenario (``scenario_of``): 1-30 agents arriving at any kind of member,
close together or apart, switch orders, 1-4 failures and graceful leaves at any moment (a
third of them two at one instant, at adjacent members), every latency model with a latency
and a beacon period and timeout drawn over [0.05, 5] (periods often not exact in binary, such
as 0.3), message loss up to 0.3, generated faults during assembly, and one run in ten in
spatial mode with a failure and loss. Every run must come to rest (a spatial run may instead
end with searchers out of range, which it must say) as one valid formation: every invariant,
no partition, every heal record valid, every switch order carried out by a wave or a reseed,
no join record into an empty formation unless it says it was void. A run that takes longer
than ``--limit`` wall seconds counts as a hang (an alarm in the worker, so even a loop outside
the event loop is caught). The failing seeds are printed with their scenarios, and written to
``--out`` as JSON, ready for ``FormationModel.from_scenario(scenario, rng=seed, **keywords)``.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import signal
import sys
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import random

from model import FormationModel, invariants

SHAPES = ("line", "column", "wedge")
NAMED = ("leader", "left_end", "right_end", "random")
LATENCY_MODELS = ("constant", "uniform", "exponential")


class Hang(Exception):
    """The run passed its wall-clock limit (raised by the worker's alarm)."""


def _alarm(signum: int, frame: object) -> None:
    raise Hang


def _duration(r: random.Random) -> float:
    """A period, timeout or latency over [0.05, 5]: log-uniform, often a decimal such as 0.3."""
    value = math.exp(r.uniform(math.log(0.05), math.log(5.0)))
    return round(value, r.choice((1, 2, 3, 17)))  # (17: a float that is not a short decimal)


def _member(r: random.Random) -> Any:
    if r.random() < 0.4:
        return {"side": r.choice(("left", "right")), "index": r.randint(0, 6)}
    return r.choice(NAMED)


def _beacons(r: random.Random) -> tuple[float, float]:
    period = max(0.05, _duration(r))
    timeout = round(r.uniform(period * 1.05, max(period * 1.1, min(5.0, period * 4))), 3)
    return period, max(timeout, round(period * 1.05, 6) + 1e-3)


def scenario_of(seed: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """The scenario and extra keywords of one seed of the search."""
    r = random.Random(seed)
    period, timeout = _beacons(r)
    loss = r.choice((0.0, 0.0, 0.0, 0.05, 0.1, 0.3))
    if r.random() < 0.1:
        return _spatial(r, period, timeout, loss)
    shape = r.choice(SHAPES)
    latency = max(0.05, _duration(r))
    events: list[dict[str, Any]] = []
    t, current = 0.0, shape
    arrivals = r.randint(1, 30)
    for _ in range(arrivals):
        t += r.choice((0.0, 0.0, latency / 3, latency, 2.5 * latency, 10 * latency))
        events.append({"t": round(t, 6), "arrive": _member(r)})
    end = t + arrivals * latency * 2
    for at in sorted(round(r.uniform(0, end), 6) for _ in range(r.choice((0, 0, 1, 2)))):
        current = r.choice([f for f in SHAPES if f != current])  # (in time order)
        events.append({"t": at, "switch": current})
    keywords: dict[str, Any] = {}
    faults = r.randint(1, min(4, arrivals))
    if r.random() < 0.15 and faults <= arrivals:  # generated faults, during assembly
        keywords = {
            "failures": r.randint(0, faults),
            "fail_at": "assembly",
            "fail_target": r.choice(("random", "leader", "left_end", "right_end", "newcomer")),
        }
        keywords["leaves"] = min(faults - keywords["failures"], arrivals - keywords["failures"])
    else:
        placed = 0
        while placed < faults:
            at = round(r.uniform(0, end), 6)
            kind = r.choice(("fail", "fail", "leave"))
            if placed + 2 <= faults and r.random() < 0.35:  # two at once, adjacent
                side = r.choice(("left", "right"))
                k = r.randint(0, 3)
                pair = [{"side": side, "index": k + 1}, {"side": side, "index": k}]
                if k == 0:
                    pair[1] = "leader"
                if r.random() < 0.5:
                    pair.reverse()
                for who in pair:
                    events.append({"t": at, r.choice(("fail", kind)): who})
                placed += 2
            else:
                events.append({"t": at, kind: _member(r)})
                placed += 1
    events.sort(key=lambda e: e["t"])
    scenario = {
        "formation": shape,
        "latency": latency,
        "latency_model": r.choice(LATENCY_MODELS),
        "loss": loss,
        "beacon_period": period,
        "beacon_timeout": timeout,
        "events": events,
    }
    return scenario, keywords


def _spatial(
    r: random.Random, period: float, timeout: float, loss: float
) -> tuple[dict[str, Any], dict[str, Any]]:
    scenario: dict[str, Any] = {
        "mode": "spatial",
        "n_agents": r.randint(3, 12),
        "formation": r.choice(SHAPES),
        "heading": [r.choice((-1, 0, 1)), 1],
        "formation_velocity": r.choice((0.0, 0.05, 0.1)),
        "searching_velocity": r.choice((0.3, 0.6, 1.0)),
        "recovery_timeout": r.choice((10.0, 30.0)),
        "workspace": r.choice((10.0, 20.0)),
        "beacon_range": 40.0,
        "contact_range": 1.0,
        "loss": loss,
        "beacon_period": period,
        "beacon_timeout": timeout,
    }
    if r.random() < 0.5:
        x, y = r.uniform(-15, 15), r.uniform(5, 25)
        scenario["obstacles"] = [{"circle": [round(x, 3), round(y, 3), round(r.uniform(1, 3), 3)]}]
    target = r.choice(("random", "leader", "left_end", "right_end"))
    return scenario, {"failures": 1, "fail_target": target}


def problems_of(snap: dict[str, Any]) -> list[str]:
    """What is wrong with a run that says it came to rest (empty: nothing)."""
    found = [f"invariant: {v}" for v in invariants.violations(snap)]
    metrics = snap["metrics"]
    if metrics["partitions"]:
        found.append(f"{metrics['partitions']} pieces at rest")
    found += [f"heal {k} invalid" for k, h in enumerate(snap["heals"]) if not h["valid"]]
    carried = metrics["switches"] + metrics["switch_orders_by_reseed"]
    if carried != metrics["switch_orders"]:
        found.append(
            f"{metrics['switch_orders']} switch orders, {metrics['switches']} waves and "
            f"{metrics['switch_orders_by_reseed']} by reseed"
        )
    found += [
        f"join {k} into an empty formation"
        for k, j in enumerate(snap["joins"])
        if j["size_before"] == 0 and not j.get("void")
    ]
    return found


def check(seed: int, limit: float) -> tuple[int, str, str]:
    """One seed: its outcome (ok, stranded, hang, exception, not_at_rest, invalid) and detail."""
    scenario, keywords = scenario_of(seed)
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        model = FormationModel.from_scenario(scenario, rng=seed, **keywords)
        snap = model.run_to_rest(time_limit=limit)
    except (Hang, TimeoutError):
        return seed, "hang", f"more than {limit:g} s"
    except Exception as exc:  # (what the search is for: any exception is a finding)
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return seed, "exception", f"{type(exc).__name__}: {exc} ({where.filename}:{where.lineno})"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    if not snap["at_rest"]:
        why = snap.get("not_at_rest", "")
        if scenario.get("mode") == "spatial" and why.startswith("out_of_range"):
            return seed, "stranded", why
        return seed, "not_at_rest", why
    found = problems_of(snap)
    return seed, ("invalid" if found else "ok"), "; ".join(found)


def _check(args: tuple[int, float]) -> tuple[int, str, str]:
    return check(*args)


def search(start: int, runs: int, workers: int, limit: float) -> list[tuple[int, str, str]]:
    """Every seed's outcome, in seed order."""
    tasks = [(seed, limit) for seed in range(start, start + runs)]
    if workers <= 1:
        return [check(*task) for task in tasks]
    with multiprocessing.get_context("fork").Pool(workers, maxtasksperchild=200) as pool:
        return sorted(pool.imap_unordered(_check, tasks, chunksize=8))


def main() -> None:
    """Search, print the outcome counts and every failing seed; exit 1 if any failed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="200 runs")
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--start", type=int, default=0, help="the first seed")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--limit", type=float, default=30.0, help="wall seconds a run may take")
    parser.add_argument("--out", type=Path, default=None, help="write the failing seeds here")
    args, _ = parser.parse_known_args()  # (python -m benchmarks passes --sweep, --huge on)
    runs = 200 if args.quick else args.runs
    if runs < 1 or args.workers < 1 or not args.limit > 0:
        parser.error("--runs and --workers must be at least 1 and --limit above 0")
    t0 = time.perf_counter()
    outcomes = search(args.start, runs, args.workers, args.limit)
    wall = time.perf_counter() - t0
    counts = Counter(kind for _, kind, _ in outcomes)
    print(
        f"fault search: {runs} scenarios (seeds {args.start}-{args.start + runs - 1}) in "
        f"{wall:.1f} s on {args.workers} workers"
    )
    for kind in ("ok", "stranded", "hang", "exception", "not_at_rest", "invalid"):
        print(f"  {kind:12} {counts.get(kind, 0)}")
    failed = [o for o in outcomes if o[1] not in ("ok", "stranded")]
    for seed, kind, detail in failed[:50]:
        scenario, keywords = scenario_of(seed)
        print(f"seed {seed}: {kind}: {detail}\n  {json.dumps(scenario)} {keywords}")
    if args.out is not None:
        records = [
            {"seed": s, "outcome": k, "detail": d, "scenario": scenario_of(s)[0],
             "keywords": scenario_of(s)[1]}
            for s, k, d in failed
        ]  # fmt: skip
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(records, indent=1) + "\n", encoding="utf-8")
    if failed:
        sys.exit(1)


if __name__ == "__main__":
    main()
