"""``templates``: a newcomer attaches at the free attachment point it reaches first, the outer
end of the side it meets; no balance maneuvers, no switching (docs/baselines.md, "templates")."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from model.protocol.baselines.common import (
    LEFT,
    RIGHT,
    BaselineController,
    BaselineSignal,
    Note,
    agent_frame_offset,
)
from model.protocol.state import Alignment, Formation, Role
from model.world.geometry import ideal_slot

if TYPE_CHECKING:
    from collections.abc import Callable

    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger
    from model.protocol.messages import Message

S = BaselineSignal


class Templates(BaselineController):
    """The local-templates family of Table 4.1 (free attachment points)."""

    name = "templates"

    def __init__(self, send: Callable[[Message], None], ledger: Ledger) -> None:
        super().__init__(send, ledger)
        self.index: dict[FormationAgent, int] = {ledger.leader: 0}  # each member's own hop count
        self.ends = {LEFT: 0, RIGHT: 0}  # the index of the last point taken on each side
        self.handlers = {
            S.ATTACH_REQUEST: self._on_request,
            S.ATTACH_FORWARD: self._on_request,
            S.ATTACH: self._on_attach,
        }

    def discovered(self, agent: FormationAgent, member: FormationAgent, cause: Any) -> None:
        """The newcomer asks the member it met for a free attachment point."""
        note = Note(agent=agent, position=agent_frame_offset(agent))
        self.send(S.ATTACH_REQUEST, agent, member, cause, note)

    def switch(self, leader: FormationAgent, target: Formation, cause: Any) -> None:
        """Refused: a script is refused when the model is built, an order_switch here."""
        raise ValueError(f"order_switch({str(target)!r}): templates cannot switch formations")

    def _side_for(self, member: FormationAgent, note: Note) -> str:
        """The side whose free point the newcomer reaches first, seen from the member it is at.

        In spatial mode the newcomer senses the free points and heads for the nearest one
        (Krishnanand & Ghose; [7]: "an attractive vector ... towards the closest site").
        """
        if member.F is Formation.COLUMN:
            return RIGHT  # a column's one attachment point is behind its tail
        if member.model.mode == "spatial":
            return min((LEFT, RIGHT), key=lambda side: self._distance_to_free(side, note))
        if member.R is not Role.LEADER:
            return LEFT if member.A is Alignment.LEFT else RIGHT
        return LEFT if note.position[0] < 0.0 else RIGHT

    def _distance_to_free(self, side: str, note: Note) -> float:
        """How far the newcomer is from the free point at the end of a side (units of d)."""
        x, y = ideal_slot(self.ledger.leader.F, side, self.ends[side] + 1)
        return math.hypot(x - note.position[0], y - note.position[1])

    def _on_request(self, msg: Message) -> None:
        member, note = msg.receiver, msg.payload
        side = note.extra.get("side") or self._side_for(member, note)
        outward = member.neighbour(side)
        if member.R is not Role.LEADER and member.join_side != side:
            outward = member.neighbour(member.inward_side)  # (spatial: across the leader)
        if outward is not None:  # the point is taken: on towards the end of the side
            forward = Note(agent=note.agent, position=note.position, extra={"side": side})
            self.send(S.ATTACH_FORWARD, member, outward, msg.cause, forward)
            return
        newcomer = note.agent
        member.set_neighbour(side, newcomer)  # the point is this newcomer's from now on
        index = self.index[member] + 1
        self.ends[side] = max(self.ends[side], index)
        self.send(
            S.ATTACH, member, newcomer, msg.cause, Note(slot=(side, index), formation=member.F)
        )

    def _on_attach(self, msg: Message) -> None:
        agent, note = msg.receiver, msg.payload
        side, index = note.slot
        inward = msg.sender
        left, right = (None, inward) if side == LEFT else (inward, None)
        self.index[agent] = index
        self.take_slot(agent, note.formation, note.slot, left, right)
        self.record_join(agent, side, hops=index)
