"""``assigned``: the leader knows N and every id, collects every position on each arrival,
solves the slot assignment of least total travel and sends each agent that changes its slot
(or its neighbours) the new one (docs/baselines.md, "assigned")."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from model.protocol.baselines.common import (
    LEFT,
    RIGHT,
    BaselineController,
    BaselineSignal,
    Note,
    Slot,
    agent_frame_offset,
    chain_links,
    slot_offset,
)
from model.protocol.state import Formation, Role, Signal, Status

if TYPE_CHECKING:
    from collections.abc import Callable

    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger
    from model.protocol.messages import Message

S = BaselineSignal
#: The election timeout, in hops of a self-addressed timer: 8 latencies at least 0.5 each, more
#: than the round trip of an election and its answer (at most 3 latencies, uniform model).
ELECTION_HOPS = 8


def slot_sets(formation: Formation, followers: int) -> list[list[Slot]]:
    """The balanced slot sets of a shape with this many followers (two when one side is longer)."""
    if formation is Formation.COLUMN:
        return [[(RIGHT, k) for k in range(1, followers + 1)]]
    small, odd = divmod(followers, 2)
    base = [(side, k) for k in range(1, small + 1) for side in (RIGHT, LEFT)]
    if not odd:
        return [base]
    return [[*base, (RIGHT, small + 1)], [*base, (LEFT, small + 1)]]


def assign(formation: Formation, positions: list[tuple[float, float]]) -> tuple[list[Slot], float]:
    """Each agent's slot (least total travel over the balanced slot sets) and the cost.

    An agent already on a slot of the new set keeps it: with distances as costs (a metric),
    swapping it back onto its own slot never adds travel (triangle inequality), so the agents
    left over are solved alone, exactly, by ``linear_sum_assignment``.
    """
    best: tuple[list[Slot], float] | None = None
    points = np.asarray(positions, dtype=float).reshape(-1, 2)
    for slots in slot_sets(formation, len(positions)):
        targets = np.asarray([slot_offset(formation, s) for s in slots], dtype=float)
        free = {key: j for j, key in enumerate(map(tuple, np.round(targets, 9).tolist()))}
        chosen: list[int] = [-1] * len(points)
        for i, key in enumerate(map(tuple, np.round(points, 9).tolist())):
            j = free.pop(key, None)  # an agent on a slot of the new set keeps it
            if j is not None:
                chosen[i] = j
        fixed = [i for i, c in enumerate(chosen) if c >= 0]
        rest = [i for i, c in enumerate(chosen) if c < 0]
        open_slots = sorted(free.values())
        total = 0.0
        if fixed:
            moved = points[fixed] - targets[[chosen[i] for i in fixed]]
            total = float(np.linalg.norm(moved, axis=1).sum())
        if rest:
            cost = np.linalg.norm(
                points[rest][:, None, :] - targets[open_slots][None, :, :], axis=2
            )
            rows, cols = linear_sum_assignment(cost)
            total += float(cost[rows, cols].sum())
            for r, c in zip(rows, cols, strict=True):
                chosen[rest[r]] = open_slots[c]
        if best is None or total < best[1] - 1e-9:  # a tie keeps the longer right side
            best = ([slots[c] for c in chosen], total)
    assert best is not None
    return best


@dataclass
class Round:
    """One join or switch the leader is working on: the positions it still waits for."""

    kind: str  # "join" or "switch"
    cause: Any
    newcomer: FormationAgent | None = None
    formation: Formation | None = None
    positions: dict[FormationAgent, tuple[float, float]] = field(default_factory=dict)
    waiting: int = 0


class Assigned(BaselineController):
    """The leader-assigned-targets family of Table 4.1 ("using local information")."""

    name = "assigned"

    def __init__(self, send: Callable[[Message], None], ledger: Ledger) -> None:
        super().__init__(send, ledger)
        self.leader = ledger.leader
        self.book: dict[FormationAgent, tuple[Formation, Slot, Any, Any]] = {}  # the leader's
        self.queue: deque[Round] = deque()
        self.round: Round | None = None
        self.formation = self.leader.F  # the shape the leader assigns
        self.handlers = {
            S.JOIN_REQUEST: self._on_request,
            S.JOIN_FORWARD: self._on_request,
            S.POSITION_QUERY: self._on_query,
            S.POSITION_REPLY: self._on_reply,
            S.ASSIGN: self._on_assign,
            Signal.SILENCE: self._on_silence,
            Signal.DEPART: self._on_depart,
            S.LEAVE_NOTICE: self._on_report,
            S.HAND_OVER: self._on_hand_over,
            S.FAILURE_REPORT: self._on_report,
            S.ELECTION: self._on_election,
            S.ELECTION_ANSWER: self._on_answer,
            S.ELECTION_TIMER: self._on_timer,
            S.COORDINATOR: self._on_coordinator,
        }
        self.electing: dict[FormationAgent, bool] = {}  # an election under way: answered yet?
        self.failed: set[FormationAgent] = set()
        self.elections = 0

    def discovered(self, agent: FormationAgent, member: FormationAgent, cause: Any) -> None:
        """The newcomer asks the member it met to join, telling where it is."""
        note = Note(agent=agent, position=agent_frame_offset(agent))
        self.send(S.JOIN_REQUEST, agent, member, cause, note)

    def switch(self, leader: FormationAgent, target: Formation, cause: Any) -> None:
        """A switch is a round like a join: positions in, a new assignment out."""
        self.queue.append(Round("switch", cause, formation=target))
        self._next_round()

    # --- handlers ------------------------------------------------------------------------
    def _on_request(self, msg: Message) -> None:
        member, note = msg.receiver, msg.payload
        if member is not self.leader:  # every member knows the leader: one hop to it
            self.send(S.JOIN_FORWARD, member, self.leader, msg.cause, note)
            return
        newcomer = note.agent
        self.queue.append(Round("join", msg.cause, newcomer=newcomer))
        self.queue[-1].positions[newcomer] = note.position
        self._next_round()

    def _next_round(self) -> None:
        if self.round is not None or not self.queue:
            return
        self.round = rnd = self.queue.popleft()
        members = list(self.book)
        rnd.waiting = len(members)
        for agent in members:
            self.send(S.POSITION_QUERY, self.leader, agent, rnd.cause)
        if not members:
            self._finish()

    def _on_query(self, msg: Message) -> None:
        agent = msg.receiver
        note = Note(position=agent_frame_offset(agent))
        self.send(S.POSITION_REPLY, agent, msg.sender, msg.cause, note)

    def _on_reply(self, msg: Message) -> None:
        rnd = self.round
        assert rnd is not None
        rnd.positions[msg.sender] = msg.payload.position
        rnd.waiting -= 1
        if rnd.waiting == 0:
            self._finish()

    def _finish(self) -> None:
        """Solve the assignment and send every agent whose slot or neighbours change its new one."""
        rnd = self.round
        assert rnd is not None
        if rnd.kind == "switch":
            self.formation = rnd.formation
            self.ledger.record_switch_start(self.leader)
        agents = [a for a in self.book] + ([rnd.newcomer] if rnd.newcomer is not None else [])
        slots, _ = assign(self.formation, [rnd.positions[a] for a in agents])
        book = dict(zip(agents, slots, strict=True))
        links = chain_links(book, self.leader)
        self.leader.F = self.formation
        self.leader.left_n, self.leader.right_n = links[self.leader]
        for agent in agents:
            record = (self.formation, book[agent], *links[agent])
            if self.book.get(agent) != record:
                self.book[agent] = record
                note = Note(slot=book[agent], left=record[2], right=record[3])
                note.formation = self.formation
                self.send(S.ASSIGN, self.leader, agent, rnd.cause, note)
        self.round = None
        self._next_round()

    def _on_assign(self, msg: Message) -> None:
        agent, note = msg.receiver, msg.payload
        newcomer = agent.SF is Status.FREE
        self.take_slot(agent, note.formation, note.slot, note.left, note.right)
        if newcomer:
            self.record_join(agent, note.slot[0])

    # --- failures (docs/baselines.md, "assigned", heal) ----------------------------------
    def _on_silence(self, msg: Message) -> None:
        """A neighbour has missed a member's beacon: report it, or elect if it was the leader."""
        agent, failed = msg.receiver, msg.sender
        if failed is self.leader:
            self._elect(agent, msg.cause)
        elif agent is self.leader:
            self._lost(failed, msg.cause)
        else:
            self.send(S.FAILURE_REPORT, agent, self.leader, msg.cause, Note(agent=failed))

    def _on_report(self, msg: Message) -> None:
        self._lost(msg.payload.agent, msg.cause)

    def _on_depart(self, msg: Message) -> None:
        """A member leaves gracefully: it tells the leader, or, leading, hands its book on."""
        agent = msg.receiver
        if agent is not self.leader:
            self.send(S.LEAVE_NOTICE, agent, self.leader, msg.cause, Note(agent=agent))
            return
        successor = max(self.book, key=lambda a: a.unique_id)  # the highest id, as bully's
        self.send(S.HAND_OVER, agent, successor, msg.cause, Note(agent=agent))

    def _on_hand_over(self, msg: Message) -> None:
        """The successor leads: the leader's slot, the book it was handed, a reassignment."""
        agent, old = msg.receiver, msg.payload.agent
        self.failed.add(old)
        self.book.pop(agent, None)
        self.leader = agent
        self.ledger.note_takeover(agent)
        agent.R = Role.LEADER
        self.take_slot(agent, self.formation, ("leader", 0), None, None)
        self.queue.append(Round("heal", msg.cause))
        self._next_round()

    def _lost(self, failed: FormationAgent, cause: Any) -> None:
        """The leader drops a failed follower from its book and reassigns the rest."""
        if failed in self.failed:
            return  # (its other neighbour reported it too)
        self.failed.add(failed)
        self.book.pop(failed, None)
        self.queue.append(Round("heal", cause))
        self._next_round()

    def _elect(self, agent: FormationAgent, cause: Any) -> None:
        """Bully: ask every higher id; whoever hears no answer in time is the coordinator."""
        if agent in self.electing:
            return
        self.electing[agent] = False
        for other in self._roster_all():
            if other.unique_id > agent.unique_id:
                self.send(S.ELECTION, agent, other, cause)
        self.send(S.ELECTION_TIMER, agent, agent, cause, Note(extra={"hops": ELECTION_HOPS}))

    def _roster_all(self) -> list[FormationAgent]:
        """The ids an agent knows: every member's, the failed leader's included."""
        return [self.leader, *self.book]

    def _on_election(self, msg: Message) -> None:
        self.send(S.ELECTION_ANSWER, msg.receiver, msg.sender, msg.cause)
        self._elect(msg.receiver, msg.cause)

    def _on_answer(self, msg: Message) -> None:
        if msg.receiver in self.electing:
            self.electing[msg.receiver] = True

    def _on_timer(self, msg: Message) -> None:
        agent, hops = msg.receiver, msg.payload.extra["hops"] - 1
        if hops > 0:
            self.send(S.ELECTION_TIMER, agent, agent, msg.cause, Note(extra={"hops": hops}))
            return
        if self.electing.get(agent) is False:  # no higher id answered: it leads
            self._take_over(agent, msg.cause)

    def _take_over(self, agent: FormationAgent, cause: Any) -> None:
        """The coordinator tells every other member, takes the leader's slot and reassigns."""
        old = self.leader
        self.failed.add(old)
        others = [a for a in self.book if a is not agent]
        for other in others:
            self.send(S.COORDINATOR, agent, other, cause)
        self.electing.clear()
        self.elections += 1
        self.leader = agent
        self.ledger.note_takeover(agent)
        agent.R = Role.LEADER
        self.take_slot(agent, self.formation, ("leader", 0), None, None)
        self.book = {a: None for a in others}  # the book died with the old leader
        self.round = None
        self.queue.clear()
        self.queue.append(Round("heal", cause))
        self._next_round()

    def _on_coordinator(self, msg: Message) -> None:
        self.electing.pop(msg.receiver, None)

    def metrics(self) -> dict[str, Any]:
        """Slot changes of placed members, and elections held."""
        return {"moves": self.moves, "elections": self.elections}
