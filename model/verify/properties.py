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


def describe_formation(formation: tuple) -> str:
    """E.g. ``wedge L2 R1`` for a formation of terminal slots."""
    shape, slots = formation
    left = sum(1 for role, _, _ in slots if role == "left_follower")
    right = sum(1 for role, _, _ in slots if role == "right_follower")
    return f"{shape} L{left} R{right}"


def confluence(result: Result) -> str:
    """Whether every terminal state is the same formation, and if not, whether that is allowed."""
    found = formations(result)
    if len(found) <= 1:
        return "confluent: one terminal formation"
    names = ", ".join(describe_formation(f) for f in found)
    bad = any(t.problems for t in result.terminals)
    allowed = (
        "not all valid"
        if bad
        else "all valid; they differ in which side holds the extra member, which the thesis "
        "leaves to the order of the joins (section 3.2.1 only bounds the difference by one)"
    )
    return f"{len(found)} terminal formations ({names}): {allowed}"
