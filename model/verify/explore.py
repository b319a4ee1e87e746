"""Breadth-first search of every delivery order, plain or with a persistent-set reduction."""

from __future__ import annotations

import gc
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TextIO

from model.protocol.controller import ProtocolError
from model.verify.case import Case
from model.verify.world import Saved, Transition, World, independent, relabel
from model.world import invariants
from model.world.shape import frame_offsets

PROGRESS_EVERY = 2.0  # seconds between progress lines
NOTHING: frozenset = frozenset()  # the transitions a plain search remembers taking


@dataclass
class Failure:
    """A transition that raised: a gap in the rules (ProtocolError) or a crash."""

    state: int
    transition: Transition
    error: str


@dataclass
class Terminal:
    """A state with nothing left to deliver or happen, and what is wrong with it."""

    state: int
    problems: list[str]
    formation: tuple
    at_rest: bool = True  # no agent keeps mail or waits (else the state is a deadlock)


@dataclass
class Result:
    """What one search found."""

    case: Case
    reduced: bool
    states: int = 0
    transitions: int = 0
    executed: int = 0  # transitions actually taken (the rest read off commuting squares)
    slept_taken: int = 0  # slept edges taken because their square could not be read
    seconds: float = 0.0
    complete: bool = True
    max_link: int = 0
    max_in_flight: int = 0
    terminals: list[Terminal] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    succ: list[list[int]] = field(default_factory=list)
    parent: list[tuple[int, Transition] | None] = field(default_factory=list)
    firings: set[tuple] = field(default_factory=set)
    ambiguous: set[tuple] = field(default_factory=set)

    def path_to(self, state: int) -> list[Transition]:
        """The transitions from the initial state to a state (shortest in the searched graph)."""
        steps: list[Transition] = []
        while (link := self.parent[state]) is not None:
            state, transition = link
            steps.append(transition)
        return steps[::-1]


def formation_of(snapshot: dict[str, Any]) -> tuple:
    """The terminal formation up to which agent holds which slot: shape, roles and slots."""
    roles = {a["id"]: a["role"] for a in snapshot["agents"]}
    slots = sorted(
        (roles[i], round(x, 6) + 0.0, round(y, 6) + 0.0)
        for i, (x, y) in frame_offsets(snapshot).items()
    )
    return (snapshot["formation"], tuple(slots))


def terminal_problems(world: World, snapshot: dict[str, Any]) -> list[str]:
    """Every way a terminal state is not a valid formation at rest (after faults: of every
    survivor, in one chain)."""
    problems = invariants.violations(snapshot)
    if world.case.faults:
        for a in snapshot["agents"]:
            if a["role"] == "free":
                problems.append(f"survivor {a['id']} is left out of the formation")
        pieces = snapshot["metrics"]["partitions"]
        if pieces:
            problems.append(f"the members form {pieces} separate chains")
    leader = world.model.leader_agent
    if not leader.is_leader:
        problems.append(f"the model's leader {leader.unique_id} is not a leader")
    if str(leader.F) != str(_target(world.case)):
        problems.append(f"shape {leader.F}, expected {_target(world.case)}")
    for a in world.agents:
        if a.SF.value == "in_formation" and a.F is not leader.F:
            problems.append(f"agent {a.unique_id} performs {a.F}, the leader {leader.F}")
    return problems


def _target(case: Case) -> Any:
    shape = case.formation
    for e in case.events:
        if e.switch is not None:
            shape = e.switch
    return shape


class Recorder:
    """Wraps the controller's fire to note each firing: (marking, signal, row, marking after).

    For an unblocked agent it also notes every (marking, signal) where more than one row
    that is not a deferral row holds (``model.controller.guard_holds``, the reference).
    """

    def __init__(self, world: World, firings: set[tuple], ambiguous: set[tuple]) -> None:
        from model.protocol.controller import _select, guard_holds
        from model.protocol.rules import TABLE, rows_for
        from model.verify.petri.net import marking_of

        controller = world.model.controller
        inner = controller.fire
        index = {id(rule): i for i, rule in enumerate(TABLE)}

        inside: list[list] = []  # per firing under way: the agent and its marking after

        def fire(agent: Any, msg: Any) -> bool:
            if inside and inside[-1][0] is agent and inside[-1][1] is None:
                inside[-1][1] = marking_of(agent)  # a row's own output fires inside it
            before = marking_of(agent)
            rule = _select(agent, msg)
            if agent.ready and not agent.held:
                holding = [
                    r.label
                    for r in rows_for(msg.signal)
                    if "DEFER" not in r.actions and guard_holds(r, agent, msg)
                ]
                if len(holding) > 1:
                    ambiguous.add((before, str(msg.signal), tuple(holding)))
            inside.append([agent, None])
            try:
                done = inner(agent, msg)
            finally:
                after = inside.pop()[1]
            row = None if rule is None else index[id(rule.rule)]
            firings.add((before, str(msg.signal), row, after or marking_of(agent)))
            return done

        controller.fire = fire


def explore(
    case: Case,
    reduced: bool = True,
    max_states: int | None = None,
    time_limit: float | None = None,
    progress: TextIO | None = None,
    record_firings: bool = False,
    world_factory: Callable[[Case], World] = World,
) -> Result:
    """Search every state reachable from the case's start; stop early at a limit (incomplete).

    States are merged by their canonical hash (equal up to agent names). With ``reduced`` the
    search keeps sleep sets, named in each state's canonical labels: a delivery that commutes
    with the one just taken and was already explored from the parent is not taken again.
    Every state is still visited; no slept edge is taken, yet none is lost either: each slept
    able to reach rest: each slept edge's target is read off the commuting square that put
    it to sleep, so ``succ`` is the whole graph and the verdicts are those of the plain search.
    """
    collecting = gc.isenabled()
    gc.disable()  # (the saved states are many tuples the collector would scan again and again)
    try:
        search = _Search(case, reduced, world_factory, record_firings)
        search.run(max_states, time_limit, progress)
        if search.result.complete and reduced:
            search.fill_slept()
    finally:
        if collecting:
            gc.enable()
    result = search.result
    result.states = len(search.ids)
    result.succ = [[] for _ in range(len(search.ids))]
    for (state, _), (child, _) in search.edges.items():
        result.succ[state].append(child)
    result.succ = [sorted(set(children)) for children in result.succ]
    result.transitions = len(search.edges)
    result.slept_taken = search.slept_taken
    result.seconds = time.perf_counter() - search.start
    return result


class _Search:
    """The breadth-first search and its bookkeeping (sleep sets in canonical labels)."""

    def __init__(
        self,
        case: Case,
        reduced: bool,
        world_factory: Callable[[Case], World],
        record_firings: bool,
    ) -> None:
        self.result = Result(case=case, reduced=reduced)
        self.reduced = reduced
        self.world = world = world_factory(case)
        if record_firings:
            Recorder(world, self.result.firings, self.result.ambiguous)
        self.start = time.perf_counter()
        self.root = world.save()
        key, labels = world.labelled_key()
        self.ids: dict[bytes, int] = {key: 0}
        self.saved: dict[int, tuple[Saved, dict[int, int]]] = {0: (self.root, labels)}
        self.result.parent.append(None)
        self.sleep: list[frozenset] = [frozenset()]
        self.explored: list[set | frozenset] = [set() if reduced else NOTHING]
        self.enabled_count: list[int] = [0]
        self.expanded: set[int] = set()
        self.queue: deque[tuple[int, frozenset | None]] = deque([(0, None)])
        # (state, transition in its labels) -> (target, its labels of the state's labels)
        self.edges: dict[tuple[int, Transition], tuple[int, tuple[int, ...]]] = {}
        # the first edge into each state: (parent, transition in the parent's labels, map)
        self.tree: list[tuple[int, Transition, tuple[int, ...]] | None] = [None]
        self.slept_taken = 0  # slept edges whose square could not be read, taken instead
        self.labellings: dict[tuple, dict[int, int]] = {}
        self.shared: dict[tuple, tuple] = {}  # one tuple per transition or mapping met

    def interned(self, value: tuple) -> tuple:
        """One shared tuple for equal transitions (in labels) and equal label mappings."""
        return self.shared.setdefault(value, value)

    def _rebuild(self, sid: int) -> tuple[Saved, dict[int, int]]:
        """A state expanded before, rebuilt from the start along its first path."""
        world = self.world
        world.restore(self.root)
        for step in self.result.path_to(sid):
            world.apply(step)
        return world.save(), world.labelled_key()[1]

    def run(self, max_states: int | None, time_limit: float | None, progress: Any) -> None:
        """Expand states breadth first until none is left or a limit is reached."""
        result, world = self.result, self.world
        next_report = self.start + PROGRESS_EVERY
        while self.queue:
            now = time.perf_counter()
            if (max_states is not None and len(self.ids) >= max_states) or (
                time_limit is not None and now - self.start > time_limit
            ):
                result.complete = False
                return
            if progress is not None and now >= next_report:
                rate = len(self.ids) / (now - self.start)
                print(
                    f"verify: {len(self.ids)} states, frontier {len(self.queue)}, "
                    f"{rate:.0f} states/s",
                    file=progress,
                    flush=True,
                )
                next_report = now + PROGRESS_EVERY
            sid, only = self.queue.popleft()
            # Sleep sets may wake a state again: keep its saved state (memory for speed).
            found = self.saved.get(sid) if self.reduced else self.saved.pop(sid, None)
            snap, labels = found if found is not None else self._rebuild(sid)
            world.restore(snap)
            enabled = world.enabled()
            if only is None:
                self.expanded.add(sid)
                self.enabled_count[sid] = len(enabled)
                if world.quiescent():  # (faults may still strike from here: an edge each)
                    _check_terminal(world, sid, result)
                if not enabled:
                    continue
                asleep = self.sleep[sid]
                choices = [t for t in enabled if relabel(t, labels) not in asleep]
            else:
                choices = [t for t in enabled if relabel(t, labels) in only]
            self._expand(sid, snap, labels, choices)

    def _expand(
        self, sid: int, snap: Saved, labels: dict[int, int], choices: list[Transition]
    ) -> None:
        result, world = self.result, self.world
        names = {v: k for k, v in labels.items()}  # canonical label -> agent id here
        faulty = bool(world.case.faults)
        first = True
        for transition in choices:
            here = self.interned(relabel(transition, labels))
            if here in self.explored[sid]:
                continue  # taken already (a state woken twice)
            if not first:
                world.restore(snap)
            first = False
            result.executed += 1
            covered = self.sleep[sid] | self.explored[sid] if self.reduced else frozenset()
            if self.reduced:  # (the plain search expands a state once: nothing to remember)
                self.explored[sid].add(here)
            try:
                world.apply(transition)
            except (
                ProtocolError,
                RecursionError,
                AttributeError,
                KeyError,
                TypeError,
                ValueError,
                IndexError,
            ) as exc:
                result.failures.append(Failure(sid, transition, f"{type(exc).__name__}: {exc}"))
                continue
            key, child_labels = world.labelled_key()
            to_child = {lab: child_labels[uid] for lab, uid in names.items()}
            mapping = self.interned(tuple(to_child[i] for i in range(len(to_child))))
            child_sleep: frozenset = frozenset()
            if self.reduced:
                child_sleep = frozenset(
                    relabel(u, to_child) for u in covered if independent(u, here, faulty)
                )
            cid = self.ids.get(key)
            if cid is None:
                cid = len(self.ids)
                self.ids[key] = cid
                result.parent.append((sid, transition))
                self.tree.append((sid, here, mapping))
                self.sleep.append(child_sleep)
                self.explored.append(set() if self.reduced else NOTHING)
                self.enabled_count.append(0)
                labelling = tuple(child_labels.items())  # (one dict per labelling met)
                child_labels = self.labellings.setdefault(labelling, child_labels)
                self.saved[cid] = (world.save(like=snap), child_labels)
                self.queue.append((cid, None))
                loads = list(world.link_loads())
                result.max_link = max(result.max_link, max(loads, default=0))
                result.max_in_flight = max(result.max_in_flight, sum(loads))
            elif cid not in self.expanded:
                self.sleep[cid] &= child_sleep
            else:
                awake = self.sleep[cid] - child_sleep
                if awake:
                    self.sleep[cid] = self.sleep[cid] & child_sleep
                    self.queue.append((cid, awake))
            self.edges[(sid, here)] = (cid, mapping)

    def _square(self, state: int, u: Transition, busy: set) -> tuple | None:
        """The target of a slept edge: s = p.t and u commutes with t, so s.u = (p.u).t."""
        found = self.edges.get((state, u))
        if found is not None or self.tree[state] is None or (state, u) in busy:
            return found
        busy.add((state, u))
        parent, t, m_pt = self.tree[state]
        back = {v: k for k, v in enumerate(m_pt)}
        first = self._square(parent, relabel(u, back), busy)
        if first is None:
            return None
        via, m_pu = first
        second = self._square(via, relabel(t, dict(enumerate(m_pu))), busy)
        if second is None:
            return None
        child, m_qt = second
        mapping = tuple(m_qt[m_pu[back[x]]] for x in range(len(m_pt)))
        self.edges[(state, u)] = (child, mapping)
        return child, mapping

    def fill_slept(self) -> None:
        """Read every slept edge off its commuting square (take it where that fails)."""
        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, 20000))
        try:
            for state in sorted(self.expanded):
                for u in sorted(self.sleep[state]):
                    if self._square(state, u, set()) is None:
                        snap, labels = self._rebuild(state)
                        self.world.restore(snap)
                        names = {v: k for k, v in labels.items()}
                        self._expand(state, snap, labels, [relabel(u, names)])
                        self.slept_taken += 1
        finally:
            sys.setrecursionlimit(limit)
        self.run(None, None, None)  # states a taken edge found (none if sleep sets are sound)


def _check_terminal(world: World, sid: int, result: Result) -> None:
    snapshot = world.model.snapshot()
    problems = terminal_problems(world, snapshot)
    result.terminals.append(
        Terminal(sid, problems, formation_of(snapshot), bool(snapshot["at_rest"]))
    )


def main_progress() -> TextIO:
    """Where progress lines go."""
    return sys.stderr
