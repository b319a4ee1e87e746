"""``friends``: Fredslund & Matarić 2002. Each agent builds its id list from the heartbeats it
hears: a newcomer broadcasts its id (one transmission), every agent present answers with its
own heartbeat; each keeps its friend (the agent ahead of it on its side, by id rank) at the
place its rank requires; the conductor (the smallest id) broadcasts a switch and the list after
a failure (docs/baselines.md, "friends")."""

from __future__ import annotations

from bisect import bisect_left, insort
from typing import TYPE_CHECKING, Any

from model.protocol.baselines.common import (
    LEADER_SLOT,
    LEFT,
    RIGHT,
    BaselineController,
    BaselineSignal,
    Note,
    Slot,
)
from model.protocol.state import Formation, Role, Signal, Status

if TYPE_CHECKING:
    from collections.abc import Callable

    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger
    from model.protocol.messages import Message

S = BaselineSignal


def rank_slot(formation: Formation, rank: int) -> Slot:
    """The slot of the agent of this rank in the id order (0: the conductor)."""
    if rank == 0:
        return LEADER_SLOT
    if formation is Formation.COLUMN:
        return (RIGHT, rank)
    return (RIGHT if rank % 2 else LEFT, (rank + 1) // 2)


def rank_neighbours(formation: Formation, rank: int, size: int) -> tuple[int | None, int | None]:
    """Ranks of the (left, right) neighbours of a rank among this many agents."""
    if formation is Formation.COLUMN:
        inward, outward = rank - 1, rank + 1
        left = inward if rank > 0 else None
        return (left, outward if outward < size else None)
    if rank == 0:
        return (2 if size > 2 else None, 1 if size > 1 else None)
    inward = 0 if rank <= 2 else rank - 2
    outward = rank + 2 if rank + 2 < size else None
    return (outward, inward) if rank % 2 == 0 else (inward, outward)


class Friends(BaselineController):
    """The conductor-and-friends family (Fredslund & Matarić 2002)."""

    name = "friends"

    def __init__(self, send: Callable[[Message], None], ledger: Ledger) -> None:
        super().__init__(send, ledger)
        self.conductor = ledger.leader
        self.ids: dict[FormationAgent, float] = {self.conductor: -1.0}  # the conductor's is least
        self.present: list[FormationAgent] = [self.conductor]  # who the radio reaches
        self.view: dict[FormationAgent, set[FormationAgent]] = {self.conductor: {self.conductor}}
        # Each agent's view as its sorted ids (what it ranks itself by), and who holds each id.
        self.order: dict[FormationAgent, list[float]] = {self.conductor: [-1.0]}
        self.by_id: dict[float, FormationAgent] = {-1.0: self.conductor}
        self.awaiting: dict[FormationAgent, set[FormationAgent]] = {}  # heartbeats still due
        self.handlers = {
            S.HEARTBEAT: self._on_heartbeat,
            S.ID_LIST: self._on_list,
            Signal.SILENCE: self._on_silence,
            S.FAILURE_REPORT: self._on_report,
            Signal.DEPART: self._on_depart,
            S.LEAVE_NOTICE: self._on_report,
            S.HAND_OVER: self._on_hand_over,
        }

    def discovered(self, agent: FormationAgent, member: FormationAgent, cause: Any) -> None:
        """The newcomer broadcasts a heartbeat with its id (one transmission, heard by all)."""
        hw = float(agent.model.rng.random())  # its hardware id: a random rank among them
        while hw in self.by_id:  # (ids are distinct)
            hw = float(agent.model.rng.random())
        self.ids[agent] = hw
        self.by_id[hw] = agent
        self.view[agent] = {agent}
        self.order[agent] = [hw]
        self.awaiting[agent] = set(self.present)
        self.broadcast(S.HEARTBEAT, agent, self.present, cause)
        self.present.append(agent)

    def switch(self, leader: FormationAgent, target: Formation, cause: Any) -> None:
        """The conductor broadcasts the new formation with its id list."""
        self.ledger.record_switch_start(leader)
        leader.F = target
        self._broadcast_list(cause)
        self._derive(leader)

    def _broadcast_list(self, cause: Any, replace: bool = False) -> None:
        conductor = self.conductor
        ordered = tuple(self.by_id[i] for i in self.order[conductor])
        extra = {"replace": True} if replace else {}
        note = Note(ids=ordered, formation=conductor.F, extra=extra)
        self.broadcast(S.ID_LIST, conductor, ordered[1:], cause, note)

    def _on_heartbeat(self, msg: Message) -> None:
        """An id heard: into the view; a newcomer's heartbeat is answered with one's own."""
        agent, sender = msg.receiver, msg.sender
        grew = self._learn(agent, (sender,))
        if msg.payload.extra.get("reply"):
            waiting = self.awaiting.get(agent)
            if waiting is not None:
                waiting.discard(sender)
                if not waiting:  # every agent present has been heard: it takes its place
                    del self.awaiting[agent]
                    agent.F = sender.F
                    slot = self._derive(agent)
                    self.record_join(agent, slot[0])
                    return
        else:  # (a periodic heartbeat the newcomer hears: one transmission, one reception)
            self.send(S.HEARTBEAT, agent, sender, msg.cause, Note(extra={"reply": True}))
        if grew and agent.SF is Status.IN_FORMATION:
            self._derive(agent)

    def _on_list(self, msg: Message) -> None:
        agent, note = msg.receiver, msg.payload
        if note.extra.get("replace"):  # after a failure: the conductor's list is the list
            self._forget(agent, set(self.view[agent]) - set(note.ids))
        grew = self._learn(agent, note.ids)
        if agent.SF is Status.FREE:
            return  # (a newcomer takes its place from the heartbeats it hears)
        if not (grew or agent.F is not note.formation or note.extra):
            return  # nothing new: its place stands
        agent.F = note.formation
        self._derive(agent)

    def _learn(self, agent: FormationAgent, others: tuple[FormationAgent, ...]) -> bool:
        """Add ids to the agent's view (kept sorted); True if it grew."""
        view, order = self.view[agent], self.order[agent]
        if view.issuperset(others):
            return False
        grew = False
        for other in others:
            if other not in view:
                view.add(other)
                insort(order, self.ids[other])
                grew = True
        return grew

    def _derive(self, agent: FormationAgent) -> Slot:
        """The agent's place from its own view: its rank, its friend, its neighbours."""
        order = self.order[agent]
        rank = bisect_left(order, self.ids[agent])
        slot = rank_slot(agent.F, rank)
        left, right = rank_neighbours(agent.F, rank, len(order))
        by_id = self.by_id
        if rank == 0:
            agent.R = Role.LEADER
        self.take_slot(
            agent,
            agent.F,
            slot,
            None if left is None else by_id[order[left]],
            None if right is None else by_id[order[right]],
        )
        return slot

    def friend_of(self, agent: FormationAgent) -> FormationAgent | None:
        """The agent this one keeps at its angle: the one ahead of it on its side."""
        if agent is self.conductor:
            return None
        return agent.right_n if agent.A.value == LEFT else agent.left_n

    # --- failures (docs/baselines.md, "friends", heal) -----------------------------------
    def _forget(self, agent: FormationAgent, gone: set[FormationAgent]) -> None:
        """Drop ids from the agent's view."""
        for other in gone:
            self.view[agent].discard(other)
            self.order[agent].remove(self.ids[other])

    def _on_silence(self, msg: Message) -> None:
        """A neighbour has missed a member's heartbeat: the conductor (or the next) is told."""
        agent, failed = msg.receiver, msg.sender
        if failed is self.conductor:
            ahead = [self.by_id[i] for i in self.order[agent] if self.by_id[i] is not failed]
            if ahead and ahead[0] is agent:  # the next id: it conducts now
                self.conductor = agent
                agent.R = Role.LEADER
                self.ledger.note_takeover(agent)
                self._drop(failed, msg.cause)
            return
        if agent is self.conductor:
            self._drop(failed, msg.cause)
        else:
            self.send(S.FAILURE_REPORT, agent, self.conductor, msg.cause, Note(agent=failed))

    def _on_report(self, msg: Message) -> None:
        self._drop(msg.payload.agent, msg.cause)

    def _on_depart(self, msg: Message) -> None:
        """A member leaves gracefully: it tells the conductor, or, conducting, the next id."""
        agent = msg.receiver
        if agent is not self.conductor:
            self.send(S.LEAVE_NOTICE, agent, self.conductor, msg.cause, Note(agent=agent))
            return
        order = self.order[agent]
        successor = self.by_id[order[1]]
        self.send(S.HAND_OVER, agent, successor, msg.cause, Note(agent=agent))

    def _on_hand_over(self, msg: Message) -> None:
        agent = msg.receiver
        self.conductor = agent
        agent.R = Role.LEADER
        self.ledger.note_takeover(agent)
        self._drop(msg.payload.agent, msg.cause)

    def _drop(self, failed: FormationAgent, cause: Any) -> None:
        """The conductor drops a failed id and broadcasts the list that replaces every view."""
        conductor = self.conductor
        if failed not in self.view[conductor]:
            return  # (its other neighbour reported it too)
        self._forget(conductor, {failed})
        if failed in self.present:
            self.present.remove(failed)
        self._broadcast_list(cause, replace=True)
        self._derive(conductor)
