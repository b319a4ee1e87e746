"""The verdicts of one search: gaps, deadlock, livelock, channels, terminal states, confluence."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from graphlib import CycleError, TopologicalSorter

from model.verify.explore import Result

PROPERTIES = ("no gap", "no deadlock", "no livelock", "bounded channels", "valid rest")


@dataclass(frozen=True)
class Verdict:
    """One property: holds, fails (with the state that shows it) or is not established."""

    name: str
    status: str  # "holds", "FAILS" or "unknown"
    detail: str = ""
    witness: int | None = None  # the state the counterexample trace leads to
    step: tuple | None = None  # the transition that fails from there (a gap)


def can_reach_rest(result: Result) -> set[int]:
    """The states from which rest (a terminal state where no agent waits) is reachable."""
    preds: list[list[int]] = [[] for _ in result.succ]
    for state, children in enumerate(result.succ):
        for child in children:
            preds[child].append(state)
    good = {t.state for t in result.terminals if t.at_rest}
    queue = deque(good)
    while queue:
        state = queue.popleft()
        for p in preds[state]:
            if p not in good:
                good.add(p)
                queue.append(p)
    return good


def _cycle(result: Result, among: set[int] | None = None) -> list[int] | None:
    """One cycle of the state graph (restricted to some states), or None."""
    graph = {
        s: [c for c in children if among is None or c in among]
        for s, children in enumerate(result.succ)
        if among is None or s in among
    }
    try:
        TopologicalSorter(graph).prepare()
    except CycleError as exc:
        return list(exc.args[1])
    return None


def verdicts(result: Result) -> list[Verdict]:
    """The verdict on each property (a failing one names the shallowest witness)."""
    out: list[Verdict] = []
    if result.failures:
        first = min(result.failures, key=lambda f: f.state)
        out.append(Verdict("no gap", "FAILS", first.error, first.state, first.transition))
    else:
        out.append(_unknown_or("no gap", result, "no ProtocolError, every message handled"))
    if not result.complete:
        out += [
            Verdict("no deadlock", "unknown", "search stopped early"),
            Verdict("no livelock", "unknown", "search stopped early"),
            Verdict("bounded channels", "unknown", f"max {result.max_link} per link so far"),
        ]
    else:
        good = can_reach_rest(result)
        stuck = sorted(set(range(result.states)) - good)
        if stuck:
            out.append(
                Verdict("no deadlock", "FAILS", f"{len(stuck)} states cannot reach rest", stuck[0])
            )
        else:
            out.append(Verdict("no deadlock", "holds", "rest is reachable from every state"))
        loop = _cycle(result, set(stuck)) if stuck else None
        if loop:
            out.append(
                Verdict("no livelock", "FAILS", f"a cycle of {len(loop) - 1} states", loop[0])
            )
        else:
            any_cycle = _cycle(result)
            note = "the state graph is acyclic" if any_cycle is None else "cycles all reach rest"
            out.append(Verdict("no livelock", "holds", note))
        out.append(
            Verdict(
                "bounded channels",
                "holds",
                f"max {result.max_link} per link, {result.max_in_flight} in flight",
            )
        )
    bad = [t for t in result.terminals if t.problems]
    if bad:
        first = min(bad, key=lambda t: t.state)
        out.append(Verdict("valid rest", "FAILS", "; ".join(first.problems[:3]), first.state))
    else:
        out.append(
            _unknown_or("valid rest", result, f"all {len(result.terminals)} terminal states valid")
        )
    return out


def _unknown_or(name: str, result: Result, detail: str) -> Verdict:
    if result.complete:
        return Verdict(name, "holds", detail)
    return Verdict(name, "unknown", "none found before the search stopped")


def formations(result: Result) -> list[tuple]:
    """The distinct terminal formations, up to which agent holds which slot."""
    return sorted({t.formation for t in result.terminals})


def confluence(result: Result) -> str:
    """Whether every terminal state is the same formation, and if not, how they differ."""
    found = formations(result)
    if len(found) <= 1:
        return "confluent: one terminal formation"
    names = ", ".join(describe_formation(f) for f in found)
    bad = any(t.problems for t in result.terminals)
    allowed = "not all valid" if bad else "all valid; " + differences(found, result.case.faults)
    return f"{len(found)} terminal formations ({names}): {allowed}"


def differences(found: list[tuple], faults: int = 0) -> str:
    """How distinct terminal formations differ: in size, in the split between the sides
    (among those of one size), in the slots (among those of one size and split)."""
    sizes = sorted({len(slots) for _, slots in found})
    splits: dict[int, set[tuple[int, int]]] = {}
    held: dict[tuple[int, tuple[int, int]], int] = {}
    for f in found:
        split = _sides(f)
        splits.setdefault(len(f[1]), set()).add(split)
        held[(len(f[1]), split)] = held.get((len(f[1]), split), 0) + 1
    parts = []
    if len(sizes) > 1:
        why = ": the faults took agents out" if faults else ""
        parts.append(f"in size ({sizes[0]} to {sizes[-1]} agents{why})")
    uneven = [s for group in splits.values() if len(group) > 1 for s in group]
    if uneven:
        if all(abs(left - right) <= 1 for left, right in uneven):
            parts.append(
                "in which side holds the extra member, which the thesis leaves to the order "
                "of the joins (section 3.2.1 only bounds the difference by one)"
            )
        else:
            parts.append("in how the members are split between the sides")
    if any(n > 1 for n in held.values()):
        parts.append("in the slots the members hold")
    return "they differ " + "; and ".join(parts)


def _sides(formation: tuple) -> tuple[int, int]:
    """The number of left and right followers of a terminal formation."""
    roles = [role for role, _, _ in formation[1]]
    return roles.count("left_follower"), roles.count("right_follower")


def describe_formation(formation: tuple) -> str:
    """E.g. ``wedge L2 R1`` for a formation of terminal slots."""
    left, right = _sides(formation)
    return f"{formation[0]} L{left} R{right}"
