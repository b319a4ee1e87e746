"""What the explorer explores: a shape, a formation already at rest, and scripted events."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from model.modes.script import (
    ScriptEvent,
    Selector,
    check_number,
    check_switch_sequence,
    parse_events,
    parse_formation,
    parse_selector,
)
from model.protocol.state import Formation

#: The keys a verify scenario file may hold (a run scenario's, plus the verify ones).
VERIFY_KEYS = (
    "description",
    "formation",
    "base",
    "events",
    "faults",
    "latency_bound",
    "delivery_order",
    "expect",
)
MAX_FAULTS = 2  # faults per path the explorer injects at most (issue 17)


@dataclass(frozen=True)
class Case:
    """A formation of ``base`` members at rest, then the events, explored in every order."""

    formation: Formation
    base: int = 1
    events: tuple[ScriptEvent, ...] = ()
    faults: int = 0  # failures or leaves injected at any state, at most this many per path
    #: With faults: a timed event waits for the mail sent more than this before its time
    #: (None: it may come before any delivery, as if latency were unbounded).
    latency: float | None = None

    @property
    def groups(self) -> tuple[tuple[ScriptEvent, ...], ...]:
        """The events grouped by instant: a group happens at once, groups in time order."""
        out: list[list[ScriptEvent]] = []
        for event in self.events:
            if out and out[-1][0].t == event.t:
                out[-1].append(event)
            else:
                out.append([event])
        return tuple(tuple(g) for g in out)

    @property
    def n_agents(self) -> int:
        """Every agent of the case: the base members and the newcomers."""
        return self.base + sum(1 for e in self.events if e.arrive is not None)

    def name(self) -> str:
        """A short readable name with the event times, e.g. ``wedge 2+[leader,R1]@0 ->line@1``
        (arrivals at different times each carry their own: ``[leader@0,R1@2]``)."""
        arrivals = [(e.t, _selector_name(e.arrive)) for e in self.events if e.arrive is not None]
        times = {t for t, _ in arrivals}
        if len(times) == 1:
            joined = f"[{','.join(n for _, n in arrivals)}]@{times.pop():g}"
        else:
            joined = f"[{','.join(f'{n}@{t:g}' for t, n in arrivals)}]"
        switches = "".join(f" ->{e.switch}@{e.t:g}" for e in self.events if e.switch is not None)
        hurt = f" !{self.faults}" if self.faults else ""
        if self.faults and self.latency is not None:
            hurt += f" ~{self.latency:g}"
        return f"{self.formation} {self.base}+{joined}{switches}{hurt}"

    def to_json(self) -> dict[str, Any]:
        """The case as scenario keys (formation, base, events)."""
        events: list[dict[str, Any]] = []
        for e in self.events:
            if e.arrive is not None:
                events.append({"t": e.t, "arrive": _selector_json(e.arrive)})
            else:
                events.append({"t": e.t, "switch": str(e.switch)})
        out: dict[str, Any] = {"formation": str(self.formation), "base": self.base}
        out["events"] = events
        if self.faults:
            out["faults"] = self.faults
        if self.latency is not None:
            out["latency_bound"] = self.latency
        return out


def _selector_json(sel: Selector) -> Any:
    return {"side": sel.side, "index": sel.index} if sel.name == "side" else sel.name


def _selector_name(sel: Selector) -> str:
    return f"{sel.side[0].upper()}{sel.index}" if sel.name == "side" else sel.name


def make_case(
    formation: Any,
    base: Any = 1,
    events: Sequence[Any] = (),
    faults: Any = 0,
    latency_bound: Any = None,
) -> Case:
    """A case from scenario-like values, validated (ValueError naming the bad value)."""
    shape = parse_formation(formation)
    check_number(base, "base", minimum=1, integer=True)
    check_number(faults, "faults", integer=True)
    if faults > MAX_FAULTS:
        raise ValueError(f"faults {faults!r}: expected at most {MAX_FAULTS} per path")
    parsed = parse_events(list(events))
    for e in parsed:
        if e.fail is not None or e.leave is not None:
            raise ValueError("events: fail and leave are not explored yet; allowed: arrive, switch")
    check_switch_sequence(shape, parsed)
    check_members(shape, int(base), parsed)
    if not any(e.arrive is not None for e in parsed) and not any(e.switch for e in parsed):
        raise ValueError("events: nothing to explore; give at least one arrive or switch")
    bound = None
    if latency_bound is not None:
        bound = float(check_number(latency_bound, "latency_bound", strict=True))
        if not faults:
            raise ValueError("latency_bound: only with faults (it bounds mail against timeouts)")
    return Case(shape, int(base), tuple(parsed), int(faults), bound)


def check_members(shape: Formation, base: int, events: Sequence[ScriptEvent]) -> None:
    """ValueError unless every arrival at ``Lk`` or ``Rk`` meets a member of the base
    formation, at the first instant (the model's walk would silently take the side's end, or
    the leader, instead; and later the member so named depends on the delivery order)."""
    from model.verify.world import member_names  # (it builds the base formation)

    names = member_names(shape, base)
    first = min((e.t for e in events), default=0.0)
    for e in events:
        if e.arrive is None or e.arrive.name != "side":
            continue
        name = _selector_name(e.arrive)
        if e.t != first:
            raise ValueError(
                f"arrive {name}@{e.t:g}: Lk and Rk only at the first instant ({first:g}), "
                "when the formation is the base; later use leader, left_end, right_end or random"
            )
        if name not in names:
            raise ValueError(
                f"arrive {name}: {shape} of {base} has no such member; it has {', '.join(names)}"
            )


def parse_arrival(spec: str, where: str = "--arrive") -> dict[str, Any]:
    """An arrival flag ``MEMBER[@T]``: MEMBER is leader, left_end, right_end, random, Lk or Rk."""
    name, _, t = spec.partition("@")
    time = 0.0
    if t:
        try:
            time = float(t)
        except ValueError:
            raise ValueError(f"{where} {spec!r}: time {t!r} is not a number") from None
    who: Any = name
    if len(name) >= 2 and name[0] in "LR" and name[1:].isdigit():
        who = {"side": "left" if name[0] == "L" else "right", "index": int(name[1:])}
    parse_selector(who, f"{where} {spec!r}")
    return {"t": time, "arrive": who}


def read_verify_scenario(path: Path) -> tuple[Case, dict[str, Any]]:
    """A verify scenario file: the case and the whole JSON object."""
    where = f"scenario {str(path)!r}"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"{where}: cannot read ({exc.strerror})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{where}: not valid JSON ({exc})") from None
    except RecursionError:
        raise ValueError(
            f"{where}: lists and objects nested deeper than JSON reading allows"
        ) from None
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a JSON object with formation and events")
    unknown = sorted(set(data) - set(VERIFY_KEYS))
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r}; allowed: {', '.join(VERIFY_KEYS)}")
    if "events" not in data:
        raise ValueError(f"{where}: missing key 'events' (a list of arrive and switch events)")
    try:
        case = make_case(
            data.get("formation", "wedge"),
            data.get("base", 1),
            data["events"],
            data.get("faults", 0),
            data.get("latency_bound"),
        )
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    return case, dict(data)
