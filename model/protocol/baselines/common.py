"""What every baseline protocol shares: its signals, the controller interface the model drives,
slots and links, and the join records it writes into the Ledger (docs/baselines.md)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any

from model.protocol.controller import ProtocolError
from model.protocol.messages import Message
from model.protocol.state import Alignment, Formation, Role, Signal, Status
from model.world.geometry import ideal_slot

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger

LEFT, RIGHT = "left", "right"
#: A slot: (side, index); the leader's is ("leader", 0).
Slot = tuple[str, int]
LEADER_SLOT: Slot = ("leader", 0)


class BaselineSignal(StrEnum):
    """The messages of the baseline protocols (their names are the Network's tally keys)."""

    # assigned (docs/baselines.md, "assigned")
    JOIN_REQUEST = "Join request"
    JOIN_FORWARD = "Join forward"
    POSITION_REPLY = "Position reply"
    ASSIGN = "Assign"
    FAILURE_REPORT = "Failure report"
    LEAVE_NOTICE = "Leave notice"
    HAND_OVER = "Hand-over"
    COORDINATOR = "Coordinator"
    # friends
    HEARTBEAT = "Heartbeat"
    ID_LIST = "Id list"
    # templates
    ATTACH_REQUEST = "Attach request"
    ATTACH_FORWARD = "Attach forward"
    ATTACH = "Attach"


#: Baseline signals that are no message between agents (the Network does not count them):
#: none since the bully election and its timer went (issue 31).
UNCOUNTED: frozenset[BaselineSignal] = frozenset()


@dataclass(slots=True)
class Note:
    """What a baseline message carries."""

    agent: FormationAgent | None = None  # the newcomer a request is about
    position: tuple[float, float] | None = None  # a frame offset, in units of d
    slot: Slot | None = None
    left: FormationAgent | None = None
    right: FormationAgent | None = None
    formation: Formation | None = None
    ids: tuple[FormationAgent, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)


def slot_offset(formation: Formation, slot: Slot) -> tuple[float, float]:
    """The frame offset of a slot, in units of d."""
    side, index = slot
    return ideal_slot(formation, RIGHT if side == "leader" else side, index)


def chain_links(slots: dict[FormationAgent, Slot], leader: FormationAgent) -> dict:
    """(left, right) neighbour of every agent, the leader included, from a slot book."""
    at = {slot: agent for agent, slot in slots.items()}
    at[LEADER_SLOT] = leader
    links: dict[FormationAgent, tuple[FormationAgent | None, FormationAgent | None]] = {}
    links[leader] = (at.get((LEFT, 1)), at.get((RIGHT, 1)))
    for agent, (side, index) in slots.items():
        inward = at[LEADER_SLOT] if index == 1 else at.get((side, index - 1))
        outward = at.get((side, index + 1))
        links[agent] = (outward, inward) if side == LEFT else (inward, outward)
    return links


def agent_frame_offset(agent: FormationAgent) -> tuple[float, float]:
    """Where an agent is in the formation frame: its slot once placed, else its world point."""
    if agent.offset is not None:
        x, y = agent.shown_offset(agent.model.time)
        return (float(x), float(y))
    return agent.model.frame.offset_of_world(agent.world_pos)


class BaselineController:
    """The controller interface the model drives (fire, deliver, run_internal), for a baseline.

    Subclasses give ``discovered`` (a newcomer meets a member), a handler per signal, and
    ``switch`` (the leader takes a switch order); ``None`` as switch means it cannot switch.
    """

    name = "baseline"

    def __init__(self, send: Callable[[Message], None], ledger: Ledger) -> None:
        self.send_message = send
        self.ledger = ledger
        self.handlers: dict[BaselineSignal, Callable[[Message], None]] = {}
        self.moves = 0  # slot changes of members already in formation (the newcomer's not)
        self.shared: defaultdict[int, int] = defaultdict(int)  # receptions beyond the first
        self.meta: dict[FormationAgent, dict[str, Any]] = {}
        self.fired_counts: dict[str, int] = {}

    # --- the interface the model calls ---------------------------------------------------
    def fire(self, agent: FormationAgent, msg: Message) -> bool:
        """The model's input signals: only a newcomer's discovery of a member."""
        if msg.signal is not Signal.DISCOVERED or msg.sender is None:
            raise ProtocolError(f"protocol {self.name!r} takes no input {msg.signal}")
        member = msg.sender
        self.meta[agent] = {"met_role": str(member.public_role), "cause": msg.cause}
        self.discovered(agent, member, msg.cause)
        return True

    def deliver(self, msg: Message) -> None:
        """A message reaches its receiver: run its handler."""
        handler = self.handlers.get(msg.signal)  # type: ignore[call-overload]
        if handler is None:
            raise ProtocolError(f"protocol {self.name!r} has no handler for {msg.signal}")
        self.fired_counts[str(msg.signal)] = self.fired_counts.get(str(msg.signal), 0) + 1
        handler(msg)

    def run_internal(self, agent: FormationAgent) -> None:
        """The leader takes the switch orders handed to it."""
        while agent.orders:
            target = agent.orders.popleft()
            cause = self.ledger.record_switch_order(agent)
            self.switch(agent, target, cause)

    # --- to give -------------------------------------------------------------------------
    def discovered(self, agent: FormationAgent, member: FormationAgent, cause: Any) -> None:
        """A free agent has met a member."""
        raise NotImplementedError

    def switch(self, leader: FormationAgent, target: Formation, cause: Any) -> None:
        """The leader switches the formation."""
        raise NotImplementedError

    def metrics(self) -> dict[str, Any]:
        """The baseline's own counts."""
        return {"moves": self.moves}

    # --- shared actions ------------------------------------------------------------------
    def send(
        self,
        signal: BaselineSignal,
        sender: FormationAgent,
        receiver: FormationAgent,
        cause: Any,
        note: Note | None = None,
    ) -> None:
        """Put one message in flight."""
        self.send_message(Message(signal, sender, receiver, cause, note or Note()))  # type: ignore[arg-type]

    def broadcast(
        self,
        signal: BaselineSignal,
        sender: FormationAgent,
        receivers: Iterable[FormationAgent],
        cause: Any,
        note: Note | None = None,
    ) -> None:
        """One transmission heard by every receiver: a message each, counted once as sent."""
        note = note or Note()
        heard = 0
        for receiver in receivers:
            self.send(signal, sender, receiver, cause, note)
            heard += 1
        if heard > 1:  # the Network counts a message per receiver: k - 1 are no transmission
            self.shared[sender.unique_id] += heard - 1

    def take_slot(
        self,
        agent: FormationAgent,
        formation: Formation,
        slot: Slot,
        left: FormationAgent | None,
        right: FormationAgent | None,
    ) -> bool:
        """Put an agent in formation at a slot with these neighbours; True if it moved."""
        agent.F = formation
        agent.left_n, agent.right_n = left, right
        side = slot[0]
        if side != "leader":
            agent.R = Role.FOLLOWER
            agent.A = Alignment.LEFT if side == LEFT else Alignment.RIGHT
        x, y = slot_offset(formation, slot)
        was_free = agent.SF is Status.FREE
        agent.SF = Status.IN_FORMATION
        if agent.offset is None:
            agent.place((x, y))
            return True
        dx, dy = x - agent.offset[0], y - agent.offset[1]
        moved = not (math.isclose(dx, 0.0, abs_tol=1e-12) and math.isclose(dy, 0.0, abs_tol=1e-12))
        if moved:
            agent.move_by(dx, dy)
            if not was_free:
                self.moves += 1
        return moved

    def record_join(self, agent: FormationAgent, side: str, **extra: Any) -> None:
        """A newcomer has taken its place: the Ledger's join record (as rows f, g, h write it)."""
        meta = self.meta.pop(agent, {})
        self.ledger.record_place(agent, side, meta.get("met_role", "leader"), **extra)
