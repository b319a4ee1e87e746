"""The verify sweep: every concurrent arrival pattern of small formations, with and without a
switch ordered during the joins."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace
from itertools import combinations_with_replacement, zip_longest

from model.protocol.state import Formation
from model.verify.case import Case, make_case
from model.verify.world import member_names

SHAPES = tuple(Formation)
SWITCHES = tuple((a, b) for a in SHAPES for b in SHAPES if a is not b)
SWITCH_AT = 1.0  # after the arrivals at t = 0: in every order relative to their deliveries


def _selector(name: str) -> object:
    if name == "leader":
        return "leader"
    return {"side": "left" if name[0] == "L" else "right", "index": int(name[1:])}


def pattern_case(
    shape: Formation, base: int, targets: tuple[str, ...], switch: Formation | None = None
) -> Case:
    """Arrivals at t = 0 meeting these members of a base formation, then maybe a switch."""
    events: list[dict] = [{"t": 0.0, "arrive": _selector(t)} for t in targets]
    if switch is not None:
        events.append({"t": SWITCH_AT, "switch": str(switch)})
    return make_case(shape, base, events)


def patterns(shape: Formation, total: int, max_arrivals: int = 4) -> Iterator[Case]:
    """Every pattern of concurrent arrivals bringing a formation of this shape to ``total``."""
    for base in range(max(1, total - max_arrivals), total):
        names = member_names(shape, base)
        for targets in combinations_with_replacement(names, total - base):
            yield pattern_case(shape, base, targets)


def with_switch(case: Case, target: Formation) -> Case:
    """The case with one switch ordered during its joins."""
    events = [*case.to_json()["events"], {"t": SWITCH_AT, "switch": str(target)}]
    return make_case(case.formation, case.base, events)


CASE_LIMIT = 60.0  # seconds per case in the full sweep
#: Caps on every case of the small sweeps (the test command): about ten times the largest
#: case's states, so that a rule change that blows up the state space fails at once (an
#: incomplete search) instead of hanging; the time cap is the backstop.
SMALL_MAX_STATES = 5_000  # the largest fault-free small case has 446 states
SMALL_FAULT_MAX_STATES = 50_000  # the largest small fault case has 5,258
SMALL_CASE_LIMIT = 60.0  # seconds
SECTION_BUDGET = 600.0  # seconds per large section: "as far as the search gets in 10 minutes"


@dataclass(frozen=True)
class Section:
    """A titled group of cases, with a time limit per case and a budget for the whole group."""

    title: str
    cases: tuple[Case, ...]
    case_limit: float | None = None
    budget: float | None = None
    max_states: int | None = None  # states per case (a cut that reproduces, unlike time)


def _round_robin(lists: list[list[Case]]) -> tuple[Case, ...]:
    """One case of each list in turn, so that a budget cut leaves every list a share."""
    out = [c for group in zip_longest(*lists) for c in group if c is not None]
    return tuple(out)


def with_faults(
    cases: Iterable[Case], faults: int, latency_bound: float | None = None
) -> tuple[Case, ...]:
    """The cases with up to this many faults injected at any state of each path."""
    return tuple(replace(c, faults=faults, latency=latency_bound) for c in cases)


#: The small form of the fault exploration (the test command): one case of each kind.
FAULT_SMALL = (
    ("wedge", 2, ("leader",), None),
    ("line", 1, ("leader", "leader"), None),
    ("column", 2, ("R1",), "line"),
    ("wedge", 1, ("leader",), "column"),
)


def fault_sweep(name: str, faults: int, bound: float | None = None) -> list[Section]:
    """The sections of a fault sweep (issue 17): ``small`` in the test command, ``full``."""
    if name == "small":
        cases = [
            pattern_case(Formation(s), base, targets, None if sw is None else Formation(sw))
            for s, base, targets, sw in FAULT_SMALL
        ]
        return [
            Section(
                f"{_times(faults, bound)} at any state, small",
                with_faults(cases, faults, bound),
                SMALL_CASE_LIMIT,
                max_states=SMALL_FAULT_MAX_STATES,
            )
        ]
    if name != "full":
        raise ValueError(f"--sweep {name!r}: expected one of small, full")
    top = 4 if faults == 1 else 3
    switch_top = 3
    return [
        Section(
            f"{_times(faults, bound)} at any state, concurrent joins, up to {top} agents",
            with_faults(
                (c for n in range(2, top + 1) for s in SHAPES for c in patterns(s, n)),
                faults,
                bound,
            ),
            max_states=FAULT_MAX_STATES,
        ),
        Section(
            f"{_times(faults, bound)} at any state, one switch during the joins, "
            f"up to {switch_top} agents",
            with_faults(
                (
                    with_switch(c, b)
                    for n in range(2, switch_top + 1)
                    for a, b in SWITCHES
                    for c in patterns(a, n)
                ),
                faults,
                bound,
            ),
            max_states=FAULT_MAX_STATES,
        ),
    ]


def _times(faults: int, bound: float | None = None) -> str:
    text = "One fault" if faults == 1 else f"Up to {faults} faults"
    return text if bound is None else f"{text} (mail in within {bound:g} of a timeout)"


FAULT_MAX_STATES = 20_000  # states per case of the fault sweeps (larger cases: "unknown")


def sweep(name: str, faults: int = 0, latency_bound: float | None = None) -> list[Section]:
    """The sections of a sweep: ``small`` runs in the test command, ``full`` is the record."""
    if faults:
        return fault_sweep(name, faults, latency_bound)
    small = [
        Section(
            "Concurrent joins, up to 4 agents",
            tuple(c for s in SHAPES for n in (2, 3, 4) for c in patterns(s, n)),
            SMALL_CASE_LIMIT,
            max_states=SMALL_MAX_STATES,
        ),
        Section(
            "One switch during the joins, up to 3 agents",
            tuple(with_switch(c, b) for a, b in SWITCHES for n in (2, 3) for c in patterns(a, n)),
            SMALL_CASE_LIMIT,
            max_states=SMALL_MAX_STATES,
        ),
    ]
    if name == "small":
        return small
    if name == "full":
        return [
            *small,
            Section(
                "Concurrent joins, 5 agents",
                tuple(c for s in SHAPES for c in patterns(s, 5)),
                CASE_LIMIT,
            ),
            Section(
                "One switch during the joins, 4 agents",
                tuple(with_switch(c, b) for a, b in SWITCHES for c in patterns(a, 4)),
                CASE_LIMIT,
            ),
            Section(
                "One switch during the joins, 5 agents",
                _round_robin([[with_switch(c, b) for c in patterns(a, 5)] for a, b in SWITCHES]),
                CASE_LIMIT,
                SECTION_BUDGET,
            ),
            Section(
                "Concurrent joins, 6 agents",
                _round_robin([list(patterns(s, 6)) for s in SHAPES]),
                CASE_LIMIT,
                SECTION_BUDGET,
            ),
        ]
    raise ValueError(f"--sweep {name!r}: expected one of small, full")
