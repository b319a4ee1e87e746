"""``assigned``: the leader knows N and every id and keeps a book of the slot it gave each
member; on each arrival it solves the slot assignment of least total travel from its book and
the newcomer's position, and sends each agent whose slot (or neighbours) changes the new one.
A failed leader is replaced by the highest id, which asks the members for their slots
(docs/baselines.md, "assigned")."""

from __future__ import annotations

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
class Gathering:
    """A successor asking the members for their slots (the book died with the leader)."""

    cause: Any
    waiting: set[FormationAgent] = field(default_factory=set)
    records: dict[FormationAgent, tuple[Formation, Slot, Any, Any]] = field(default_factory=dict)


class Assigned(BaselineController):
    """The leader-assigned-targets family of Table 4.1 ("using local information")."""

    name = "assigned"

    def __init__(self, send: Callable[[Message], None], ledger: Ledger) -> None:
        super().__init__(send, ledger)
        self.leader = ledger.leader
        self.book: dict[FormationAgent, tuple[Formation, Slot, Any, Any]] = {}  # the leader's
        self.held: dict[FormationAgent, tuple[Formation, Slot, Any, Any]] = {}  # each agent's own
        self.formation = self.leader.F  # the shape the leader assigns
        self.handlers = {
            S.JOIN_REQUEST: self._on_request,
            S.JOIN_FORWARD: self._on_request,
            S.POSITION_REPLY: self._on_reply,
            S.ASSIGN: self._on_assign,
            Signal.SILENCE: self._on_silence,
            Signal.DEPART: self._on_depart,
            S.LEAVE_NOTICE: self._on_report,
            S.HAND_OVER: self._on_hand_over,
            S.FAILURE_REPORT: self._on_report,
            S.COORDINATOR: self._on_coordinator,
        }
        self.failed: set[FormationAgent] = set()
        self.gathering: Gathering | None = None
        self.takeovers = 0

    def discovered(self, agent: FormationAgent, member: FormationAgent, cause: Any) -> None:
        """The newcomer asks the member it met to join, telling where it is."""
        note = Note(agent=agent, position=agent_frame_offset(agent))
        self.send(S.JOIN_REQUEST, agent, member, cause, note)

    def switch(self, leader: FormationAgent, target: Formation, cause: Any) -> None:
        """A switch: a new assignment from the book, for the new shape."""
        self.ledger.record_switch_start(self.leader)
        positions = self._book_positions()
        self.formation = target
        self._reassign(positions, cause)

    # --- handlers ------------------------------------------------------------------------
    def _book_positions(self) -> dict[FormationAgent, tuple[float, float]]:
        """Where the book says every follower is: on the slot it was given (members sit still)."""
        return {a: slot_offset(rec[0], rec[1]) for a, rec in self.book.items()}

    def _on_request(self, msg: Message) -> None:
        member, note = msg.receiver, msg.payload
        if member is not self.leader:  # every member knows the leader: one hop to it
            self.send(S.JOIN_FORWARD, member, self.leader, msg.cause, note)
            return
        positions = self._book_positions()
        positions[note.agent] = note.position
        self._reassign(positions, msg.cause)

    def _reassign(self, positions: dict[FormationAgent, tuple[float, float]], cause: Any) -> None:
        """Solve the assignment and send every agent whose slot or neighbours change its new one."""
        agents = list(positions)
        slots, _ = assign(self.formation, [positions[a] for a in agents])
        book = dict(zip(agents, slots, strict=True))
        links = chain_links(book, self.leader)
        self.leader.F = self.formation
        self.leader.left_n, self.leader.right_n = links[self.leader]
        self.book = {a: rec for a, rec in self.book.items() if a in book}
        for agent in agents:
            record = (self.formation, book[agent], *links[agent])
            if self.book.get(agent) != record:
                self.book[agent] = record
                note = Note(slot=book[agent], left=record[2], right=record[3])
                note.formation = self.formation
                self.send(S.ASSIGN, self.leader, agent, cause, note)

    def _on_assign(self, msg: Message) -> None:
        agent, note = msg.receiver, msg.payload
        newcomer = agent.SF is Status.FREE
        self.held[agent] = (note.formation, note.slot, note.left, note.right)
        self.take_slot(agent, note.formation, note.slot, note.left, note.right)
        if newcomer:
            self.record_join(agent, note.slot[0])

    # --- failures (docs/baselines.md, "assigned", heal) ----------------------------------
    def successor(self) -> FormationAgent:
        """The member that leads if the leader goes: the highest id (every agent knows them)."""
        alive = [a for a in self.book if a not in self.failed]
        return max(alive, key=lambda a: a.unique_id)

    def _on_silence(self, msg: Message) -> None:
        """A neighbour has missed a member's beacon: it tells the leader, or the successor."""
        agent, failed = msg.receiver, msg.sender
        if failed is self.leader:
            heir = self.successor()
            if heir is agent:
                self._take_over(agent, msg.cause)
            else:
                self.send(S.FAILURE_REPORT, agent, heir, msg.cause, Note(agent=failed))
        elif agent is self.leader:
            self._lost(failed, msg.cause)
        else:
            self.send(S.FAILURE_REPORT, agent, self.leader, msg.cause, Note(agent=failed))

    def _on_report(self, msg: Message) -> None:
        gone = msg.payload.agent
        if gone is self.leader:  # the successor hears that the leader is gone
            if msg.receiver is not gone and self.gathering is None:
                self._take_over(msg.receiver, msg.cause)
            return
        self._lost(gone, msg.cause)

    def _on_depart(self, msg: Message) -> None:
        """A member leaves gracefully: it tells the leader, or, leading, hands its book on."""
        agent = msg.receiver
        if agent is not self.leader:
            self.send(S.LEAVE_NOTICE, agent, self.leader, msg.cause, Note(agent=agent))
            return
        heir = self.successor()
        self.send(S.HAND_OVER, agent, heir, msg.cause, Note(agent=agent))

    def _lead(self, agent: FormationAgent, old: FormationAgent) -> None:
        """The agent takes the leader's role and slot (the frame's origin)."""
        self.failed.add(old)
        self.book.pop(agent, None)
        self.leader = agent
        self.ledger.note_takeover(agent)
        agent.R = Role.LEADER
        self.take_slot(agent, self.formation, ("leader", 0), None, None)

    def _on_hand_over(self, msg: Message) -> None:
        """The successor leads with the book it was handed: a new assignment, no query."""
        agent, old = msg.receiver, msg.payload.agent
        self._lead(agent, old)
        self._reassign(self._book_positions(), msg.cause)

    def _lost(self, failed: FormationAgent, cause: Any) -> None:
        """The leader drops a failed follower from its book and reassigns the rest."""
        if failed in self.failed:
            return  # (its other neighbour reported it too)
        self.failed.add(failed)
        self.book.pop(failed, None)
        self._reassign(self._book_positions(), cause)

    def _take_over(self, agent: FormationAgent, cause: Any) -> None:
        """The successor tells every other member it leads, each answering with its slot."""
        old = self.leader
        others = [a for a in self.book if a is not agent and a not in self.failed]
        self._lead(agent, old)
        self.takeovers += 1
        self.book = {}  # the book died with the old leader
        self.gathering = Gathering(cause, waiting=set(others))
        for other in others:
            self.send(S.COORDINATOR, agent, other, cause)
        if not others:
            self._gathered()

    def _on_coordinator(self, msg: Message) -> None:
        """A member learns the new leader and tells it the slot and neighbours it was given."""
        agent = msg.receiver
        formation, slot, left, right = self.held[agent]
        note = Note(slot=slot, left=left, right=right, formation=formation)
        self.send(S.POSITION_REPLY, agent, msg.sender, msg.cause, note)

    def _on_reply(self, msg: Message) -> None:
        gathering = self.gathering
        assert gathering is not None
        note = msg.payload
        gathering.records[msg.sender] = (note.formation, note.slot, note.left, note.right)
        gathering.waiting.discard(msg.sender)
        if not gathering.waiting:
            self._gathered()

    def _gathered(self) -> None:
        """Every member has answered: the successor's book again, and its new assignment."""
        gathering = self.gathering
        assert gathering is not None
        self.gathering = None
        self.book = dict(gathering.records)
        self._reassign(self._book_positions(), gathering.cause)

    def metrics(self) -> dict[str, Any]:
        """Slot changes of placed members, and takeovers by the successor."""
        return {"moves": self.moves, "takeovers": self.takeovers}
