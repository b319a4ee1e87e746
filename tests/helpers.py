"""The tests' plain helpers (``from helpers import``): the command line (``run_cli``), a free
port, the scripted-event generator ``random_events``, the engine comparer (``both`` and
``assert_same``), running to rest valid, reading slots and chains, and the browser tests' set-up.

Hypothesis strategies live in ``strategies.py``, the slow tiers and fixtures in ``conftest.py``,
the golden record's cases in ``golden_cases.py``.
"""

from __future__ import annotations

import random
import shutil
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

from model import FormationModel, invariants
from model.world.shape import chain_positions, frame_offsets

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now (the OS picks it)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_cli(*args: str | Path) -> subprocess.CompletedProcess[str]:
    """Run ``python -m model ARGS`` from the repository root and capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "model", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


#: The example scenario of the issue.
EXAMPLE_SCENARIO: dict[str, Any] = {
    "formation": "wedge",
    "spacing": 1.0,
    "latency": 1.0,
    "heading": [0, 1],
    "events": [
        {"t": 0, "arrive": "leader"},
        {"t": 10, "arrive": {"side": "right", "index": 2}},
        {"t": 10, "arrive": "left_end"},
        {"t": 60, "switch": "line"},
        {"t": 90, "arrive": "random"},
    ],
}

SELECTORS = ("leader", "left_end", "right_end", "random")
#: random_events draws from this order (not model.FORMATIONS'): the reference seeds that
#: test_rules picked, to make every row fire, were picked with it, and the golden record's
#: ``events-*`` cases were drawn with it.
SCRIPT_FORMATIONS = ("wedge", "line", "column")


def random_events(
    seed: int,
    max_events: int = 40,
    *,
    min_events: int = 0,
    switch_chance: float = 0.1,
    max_index: int = 8,
) -> tuple[str, list[dict[str, Any]], str]:
    """A random scenario: arrivals at any kind of member, switches, equal and spread times.

    Returns the formation, the events and a latency model (drawn after the events, so a caller
    that ignores it gets the same events). The defaults are the engine and rule tests' draws;
    ``tests/golden_cases.py`` draws its recorded ``events-*`` cases with ``min_events=5,
    max_events=25, switch_chance=0.12, max_index=6``: changing the order of the draws here
    changes those events and the golden record with them.
    """
    r = random.Random(seed)
    formation = r.choice(SCRIPT_FORMATIONS)
    events: list[dict[str, Any]] = []
    t, current = 0.0, formation
    for _ in range(r.randint(min_events, max_events)):
        t += r.choice([0, 0, 0.3, 1, 2.5, 7, 30])
        if r.random() < switch_chance:
            current = r.choice([f for f in SCRIPT_FORMATIONS if f != current])
            events.append({"t": t, "switch": current})
        else:
            side = {"side": r.choice(["left", "right"]), "index": r.randint(0, max_index)}
            events.append({"t": t, "arrive": r.choice([*SELECTORS, side])})
    latency_model = r.choice(["constant", "uniform", "exponential"])
    return formation, events, latency_model


def both(engine: str, **params: Any) -> tuple[FormationModel, FormationModel]:
    """The same scenario run to rest by the per-message engine and by ``engine``."""
    runs = []
    for name in ("messages", engine):
        model = FormationModel(engine=name, **params)
        model.run_to_rest()
        runs.append(model)
    return runs[0], runs[1]


def data_rows(model: FormationModel) -> list[tuple[Any, ...]]:
    """The data collector's rows, one tuple of every column per row."""
    columns = model.datacollector.model_vars
    return [tuple(values) for values in zip(*columns.values(), strict=True)]


def assert_same(messages: FormationModel, other: FormationModel, *, every_row: bool = True) -> None:
    """``other`` (the compiled or the wave engine) ran exactly the per-message engine's run:
    snapshot, message tallies (per signal, per cause, per receiver, in all, the last delivery),
    rule firings, collected data rows, steps and time, and the generator's next draw (the same
    random stream used); and the snapshot breaks no invariant.

    ``every_row=False`` compares only the last data row (the rest's): the wave engine applies a
    join's episode at its start, so the ticks during it see its members, messages and balances
    counted at once and collect other rows than the per-message engine's (docs/protocol.md
    section 12 promises the snapshot and the tallies, not the rows in between).
    """
    snap_m, snap_o = messages.snapshot(), other.snapshot()
    assert snap_o["metrics"] == snap_m["metrics"]
    assert snap_o["joins"] == snap_m["joins"]
    assert snap_o == snap_m
    assert other.network.by_cause == messages.network.by_cause
    assert other.network.by_signal == messages.network.by_signal
    assert dict(other.network.received) == dict(messages.network.received)
    assert other.network.total == messages.network.total
    assert other.network.last_delivery == messages.network.last_delivery
    assert other.controller.fired == messages.controller.fired
    if every_row:
        assert other.datacollector.model_vars == messages.datacollector.model_vars
    else:
        assert data_rows(other)[-1] == data_rows(messages)[-1]
    assert (other.steps, other.time) == (messages.steps, messages.time)
    assert other.rng.random() == messages.rng.random()  # (the same generator stream)
    assert invariants.violations(snap_o) == []


def run_valid(model: FormationModel) -> dict[str, Any]:
    """Run to rest and fail with the violations if any invariant breaks."""
    snapshot = model.run_to_rest()
    problems = invariants.violations(snapshot)
    assert not problems, problems
    return snapshot


def slots(snapshot: dict[str, Any]) -> dict[int, tuple[float, float]]:
    """Each member's frame offset from the leader, rounded, keyed by id."""
    return {i: (round(x, 9), round(y, 9)) for i, (x, y) in frame_offsets(snapshot).items()}


def chain(snapshot: dict[str, Any]) -> dict[int, tuple[str, int]]:
    """Each member's (side, index) from the leader."""
    return chain_positions(snapshot)


def member_at(snapshot: dict[str, Any], side: str, index: int) -> int:
    """The id of the index-th member on a side (0: the leader)."""
    for ident, place in chain(snapshot).items():
        if place == (side, index) or (index == 0 and place[0] == "leader"):
            return ident
    raise AssertionError(f"no member at {side} {index}")


#: Debian's Chromium and the flags the browser tests start it with.
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
#: Where the browser tests keep their screenshots and server logs.
OUTPUT = ROOT / "test-output"
#: A sweep of a few seconds, for the notebook tests' results folder.
TINY_SWEEP = """
seeds = 2
[parameters]
n_agents = [4, 8, 16, 32]
formation = ["wedge", "column"]
arrival = ["random", "leader"]
sequential = true
arrival_interval = 1.0
"""
