"""Shared helpers for the tests: build scenarios, run them, read slots (``from helpers import``)."""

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
