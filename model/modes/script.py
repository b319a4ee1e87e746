"""Scenarios: the JSON file format, arrival policies and switch scripts, validated up front."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from model.protocol.state import Formation

FORMATIONS = tuple(f.value for f in Formation)
ARRIVAL_POLICIES = ("random", "leader", "left_end", "right_end", "alternate_ends")
NAMED_MEMBERS = ("leader", "left_end", "right_end", "random")
SIDES = ("left", "right")
EVENT_KINDS = ("arrive", "switch", "fail", "leave")
DEPARTURE_TARGETS = ("random", "leader", "left_end", "right_end", "newcomer")
FAIL_AT = ("rest", "assembly")
#: The most agents a run may have: its arrivals are built up front (a few hundred bytes each)
#: and every agent is a Mesa agent, so far beyond this a run would exhaust memory, not finish.
MAX_AGENTS = 1_000_000


@dataclass(frozen=True)
class Selector:
    """Which member a free agent meets: a named member, or the k-th follower on one side."""

    name: str  # leader, left_end, right_end, random, or "side"
    side: str = ""
    index: int = 0


@dataclass(frozen=True)
class ScriptEvent:
    """One scripted event at time t: an arrival, a switch order, a failure or a graceful leave."""

    t: float
    arrive: Selector | None = None
    switch: Formation | None = None
    fail: Selector | None = None
    leave: Selector | None = None


def parse_formation(value: Any, where: str = "formation") -> Formation:
    """A formation name, or ValueError naming the allowed ones."""
    if isinstance(value, Formation):
        return value
    if not isinstance(value, str) or value not in FORMATIONS:
        raise ValueError(f"{where} {value!r}: expected one of {', '.join(FORMATIONS)}")
    return Formation(value)


def check_number(
    value: Any,
    where: str,
    *,
    minimum: float = 0.0,
    strict: bool = False,
    integer: bool = False,
    maximum: float | None = None,
    why: str = "",
) -> float:
    """A finite number at or above (strict: above) a minimum and at most a maximum (``why``
    says why that bound), or ValueError saying so."""
    kind = "an integer" if integer else "a number"
    bound = f"> {minimum:g}" if strict else f">= {minimum:g}"
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if ok and integer:
        ok = isinstance(value, int)
    if ok:
        ok = math.isfinite(value) and (value > minimum if strict else value >= minimum)
    if not ok:
        raise ValueError(f"{where} {value!r}: expected {kind} {bound}")
    if maximum is not None and value > maximum:
        reason = f" ({why})" if why else ""
        shown = f"{maximum:,}" if integer else f"{maximum:g}"
        raise ValueError(f"{where} {value!r}: expected at most {shown}{reason}")
    return value


#: No keyword's value nests deeper than this (events: a list of objects holding an object).
MAX_NESTING = 16


def check_nesting(value: Any, where: str, limit: int = MAX_NESTING) -> Any:
    """The value, or ValueError if its lists and objects nest deeper than ``limit`` levels."""
    stack = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, Mapping):
            children = list(item.values())
        elif isinstance(item, list | tuple):
            children = list(item)
        else:
            continue
        if depth >= limit:
            raise ValueError(
                f"{where}: lists and objects nested more than {limit} deep; expected flat "
                "keyword values and a list of events"
            )
        stack.extend((child, depth + 1) for child in children)
    return value


def parse_selector(value: Any, where: str) -> Selector:
    """A member selector from a scenario event."""
    if isinstance(value, Selector):
        return value
    if isinstance(value, str):
        if value not in NAMED_MEMBERS:
            raise ValueError(
                f"{where} {value!r}: expected one of {', '.join(NAMED_MEMBERS)} "
                'or {"side": "left"|"right", "index": k}'
            )
        return Selector(value)
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"side", "index"})
        if unknown:
            raise ValueError(f"{where}: unknown key {unknown[0]!r}; allowed: side, index")
        side = value.get("side")
        if side not in SIDES:
            raise ValueError(f"{where}.side {side!r}: expected one of {', '.join(SIDES)}")
        index = check_number(value.get("index"), f"{where}.index", integer=True)
        return Selector("side", side, int(index))
    raise ValueError(
        f"{where} {value!r}: expected one of {', '.join(NAMED_MEMBERS)} "
        'or {"side": "left"|"right", "index": k}'
    )


def parse_switch(spec: Any, where: str = "switch") -> tuple[Formation, float]:
    """A switch order 'FORMATION@T' (or a (formation, t) pair)."""
    if isinstance(spec, str):
        name, sep, time = spec.partition("@")
        if not sep:
            raise ValueError(f"{where} {spec!r}: expected FORMATION@TIME, e.g. line@60")
        try:
            t = float(time)
        except ValueError:
            raise ValueError(f"{where} {spec!r}: time {time!r} is not a number") from None
    elif isinstance(spec, Sequence) and len(spec) == 2:
        name, t = spec
    else:
        raise ValueError(f"{where} {spec!r}: expected FORMATION@TIME, e.g. line@60")
    return parse_formation(name, f"{where} formation"), check_number(t, f"{where} time")


def parse_events(events: Any, where: str = "events") -> list[ScriptEvent]:
    """Scenario events, validated and sorted by time (stable for equal times)."""
    if isinstance(events, ScriptEvent):
        events = [events]
    if not isinstance(events, Sequence) or isinstance(events, str):
        raise ValueError(f"{where}: expected a list of events")
    parsed = []
    for i, event in enumerate(events):
        here = f"{where}[{i}]"
        if isinstance(event, ScriptEvent):
            parsed.append(event)
            continue
        if not isinstance(event, Mapping):
            raise ValueError(
                f"{here} {event!r}: expected an object with t and one of {', '.join(EVENT_KINDS)}"
            )
        unknown = sorted(set(event) - {"t", *EVENT_KINDS})
        if unknown:
            raise ValueError(
                f"{here}: unknown key {unknown[0]!r}; allowed: t, {', '.join(EVENT_KINDS)}"
            )
        kinds = [k for k in EVENT_KINDS if k in event]
        if len(kinds) != 1:
            raise ValueError(f"{here}: expected exactly one of {', '.join(EVENT_KINDS)}")
        t = check_number(event.get("t"), f"{here}.t")
        if "arrive" in event:
            parsed.append(ScriptEvent(float(t), arrive=parse_selector(event["arrive"], here)))
        elif kinds[0] in ("fail", "leave"):
            who = parse_selector(event[kinds[0]], f"{here}.{kinds[0]}")
            parsed.append(ScriptEvent(float(t), **{kinds[0]: who}))
        else:
            target = parse_formation(event["switch"], f"{here}.switch")
            parsed.append(ScriptEvent(float(t), switch=target))
    return sorted(parsed, key=lambda e: e.t)


def check_switch_sequence(initial: Formation, events: Iterable[ScriptEvent]) -> None:
    """ValueError for a switch to the shape the formation already has at that point."""
    current = initial
    for event in events:
        if event.switch is None:
            continue
        if event.switch is current:
            others = ", ".join(f for f in FORMATIONS if f != current)
            raise ValueError(
                f"switch at t={event.t:g} to {str(current)!r}: the formation is already "
                f"{str(current)!r} then; allowed: {others}"
            )
        current = event.switch


def generated_arrivals(n_agents: int, policy: str, interval: float) -> list[ScriptEvent]:
    """The arrivals of n_agents - 1 free agents, one every interval, met by the policy."""
    if policy not in ARRIVAL_POLICIES:
        raise ValueError(f"arrival {policy!r}: expected one of {', '.join(ARRIVAL_POLICIES)}")
    events = []
    for k in range(1, n_agents):
        name = policy
        if policy == "alternate_ends":
            name = "right_end" if k % 2 else "left_end"
        events.append(ScriptEvent(k * interval, arrive=Selector(name)))
    return events
