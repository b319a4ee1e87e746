"""The agent's controller as a place/transition net, generated from the rule table.

Places: one per value of each state variable F, R, SF, A, RN, B (exactly one of a
variable's places is marked), one ``in:`` place per input signal (mail received), one ``out:``
place per output signal (mail sent) and ``kept`` (mail a deferral row keeps). Transitions:
the rows' firing labels, unfolded so that every arc names one place: a row whose guard
allows several values of a variable, or that writes a variable it does not test, becomes one
transition per value. Arcs: a tested variable that the row does not write is read (an arc
in and an arc back out); a written one is taken from its old value and put on the new one;
the input signal is taken from its ``in:`` place; each output is put on its ``out:`` place.

What the net leaves out: the guard's ``conds`` (predicates on the message and the
bookkeeping, kept as text on the transition) and the values of the actions' data. An action
that sets a state variable from data (``ACTION_WRITES``) may put it on any of its values.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from itertools import product
from typing import Any

from model.protocol.rules import TABLE, Rule
from model.protocol.state import Alignment, Balance, Formation, NeighbourRole, Role, Signal, Status

#: The state variables of section 3.3.1, in the order a marking lists them.
VARIABLES = ("F", "R", "SF", "A", "RN", "B")
DOMAINS: dict[str, tuple[str, ...]] = {
    "F": tuple(str(v) for v in Formation),
    "R": tuple(str(v) for v in Role),
    "SF": tuple(str(v) for v in Status),
    "A": tuple(str(v) for v in Alignment),
    "RN": tuple(str(v) for v in NeighbourRole),
    "B": tuple(str(v) for v in Balance),
}
#: State variables an action sets from data (model.actions): any value may result.
ACTION_WRITES: dict[str, tuple[str, ...]] = {
    "MR:place": ("F",),
    "ML:place": ("F",),
    "COUNT": ("B",),
    "HANDOVER": ("B",),
    "TAKE_LEAD": ("B",),
    "END_SWITCH": ("B",),
    "UNZIP:leader": ("B",),
    "DISCOUNT": ("B",),
    "TAKE_OVER": ("B",),
    "TALLY": ("B",),
    "ZIP": ("A", "RN"),
    "UNZIP": ("A", "RN"),
}
KEPT = "kept"
Marking = tuple[str, ...]


def marking_of(agent: Any) -> Marking:
    """The agent's state-variable marking: the value of F, R, SF, A, RN and B."""
    return tuple(str(getattr(agent, v)) for v in VARIABLES)


def place(var: str, value: str) -> str:
    """The place of one value of a state variable, e.g. ``SF=free``."""
    return f"{var}={value}"


@dataclass(frozen=True)
class Transition:
    """One unfolded transition: its row, the values it needs and sets, its arcs."""

    id: str
    row: int  # index of the row in TABLE
    label: str
    signal: str | None  # the input signal (None for the internal rows)
    needs: tuple[tuple[str, str], ...]  # (variable, value) that must hold
    sets: tuple[tuple[str, str], ...]  # (variable, value) after firing
    inputs: tuple[tuple[str, int], ...]  # (place, weight)
    outputs: tuple[tuple[str, int], ...]
    conds: str  # the guard's predicates, as text


@dataclass(frozen=True)
class Net:
    """The generated net: places, transitions, the initial marking of a newcomer."""

    places: tuple[str, ...]
    transitions: tuple[Transition, ...]
    initial: Marking

    def arcs(self) -> list[tuple[str, str, int]]:
        """Every arc as (source, target, weight)."""
        out = []
        for t in self.transitions:
            out += [(p, t.id, w) for p, w in t.inputs]
            out += [(t.id, p, w) for p, w in t.outputs]
        return out


def _values(wanted: Any) -> tuple[str, ...]:
    if isinstance(wanted, frozenset):
        return tuple(sorted(str(v) for v in wanted))
    return (str(wanted),)


def row_writes(rule: Rule) -> set[str]:
    """The state variables a row may change: its updates and its actions' data writes."""
    written = set(rule.updates)
    for action in rule.actions:
        written.update(ACTION_WRITES.get(action, ()))
    return written


def unfold(index: int, rule: Rule) -> list[Transition]:
    """The row's transitions, one per combination of the values its arcs name."""
    written = row_writes(rule)
    choices: list[list[tuple[str, str, str | None]]] = []  # per variable: (var, old, new)
    for var in VARIABLES:
        olds = _values(rule.when[var]) if var in rule.when else None
        if var not in written:
            if olds is not None:
                choices.append([(var, v, None) for v in olds])
            continue
        olds = olds or DOMAINS[var]
        if var in rule.updates:
            news: tuple[str, ...] = (str(rule.updates[var]),)
        else:
            news = DOMAINS[var]
        choices.append([(var, o, n) for o in olds for n in news])
    signals = sorted(str(s) for s in rule.signals)
    conds = " and ".join(rule.conds)
    out = []
    for signal in signals:
        for combo in product(*choices):
            needs = tuple((v, old) for v, old, _ in combo)
            sets = tuple((v, old if new is None else new) for v, old, new in combo)
            inputs = Counter(place(v, old) for v, old, _ in combo)
            outputs = Counter(place(v, value) for v, value in sets)
            if signal != str(Signal.NONE):
                inputs[f"in:{signal}"] += 1
            if "DEFER" in rule.actions:
                outputs[KEPT] += 1
            for sig, _ in rule.outputs:
                outputs[f"out:{sig}"] += 1
            suffix = ",".join(
                f"{v}={old}" + ("" if new is None else f">{new}") for v, old, new in combo
            )
            sig_part = "" if len(signals) == 1 else f"<{signal}>"
            out.append(
                Transition(
                    id=f"t{index}{sig_part}[{suffix}]",
                    row=index,
                    label=rule.label,
                    signal=None if signal == str(Signal.NONE) else signal,
                    needs=needs,
                    sets=sets,
                    inputs=tuple(sorted(inputs.items())),
                    outputs=tuple(sorted(outputs.items())),
                    conds=conds,
                )
            )
    return out


def build(rows: tuple[Rule, ...] = TABLE) -> Net:
    """The controller's net from the rule table."""
    transitions = tuple(t for i, rule in enumerate(rows) for t in unfold(i, rule))
    places = {place(v, value) for v in VARIABLES for value in DOMAINS[v]}
    for t in transitions:
        places.update(p for p, _ in t.inputs)
        places.update(p for p, _ in t.outputs)
    return Net(tuple(sorted(places)), transitions, newcomer(Formation.WEDGE))


def newcomer(formation: Formation) -> Marking:
    """The marking of a free agent as it appears (model.agents)."""
    return (str(formation), "leader", "free", "right", "leader", "balanced")


def first_leader(formation: Formation) -> Marking:
    """The marking of the formation's first member, the initial leader."""
    return (str(formation), "leader", "in_formation", "right", "leader", "balanced")


def enabled(t: Transition, marking: Marking) -> bool:
    """True when the marking has the values the transition needs (mail comes from outside)."""
    return all(marking[VARIABLES.index(v)] == value for v, value in t.needs)


def fire(t: Transition, marking: Marking) -> Marking:
    """The marking after the transition."""
    values = list(marking)
    for v, value in t.sets:
        values[VARIABLES.index(v)] = value
    return tuple(values)


def reachability(net: Net, starts: list[Marking]) -> dict[Marking, set[tuple[str, Marking]]]:
    """The single-agent net's reachability graph: marking -> {(row label, next marking)}."""
    graph: dict[Marking, set[tuple[str, Marking]]] = {}
    todo = list(starts)
    while todo:
        m = todo.pop()
        if m in graph:
            continue
        graph[m] = set()
        for t in net.transitions:
            if enabled(t, m):
                nxt = fire(t, m)
                graph[m].add((t.label, nxt))
                if nxt not in graph:
                    todo.append(nxt)
    return graph


def starts() -> list[Marking]:
    """Every marking an agent starts in: a newcomer or a first leader, of any shape."""
    return [f(shape) for shape in Formation for f in (newcomer, first_leader)]
