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
from model.protocol.state import Formation, Status

if TYPE_CHECKING:
    from collections.abc import Callable

    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger
    from model.protocol.messages import Message

S = BaselineSignal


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
        }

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
