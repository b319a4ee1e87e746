"""The per-message engine: every message delivered one by one, and the interface of every engine.

An engine is the strategy by which a run's work gets done. The model asks it four things and
never asks which engine it is: where a member sits (``place_of``), which member lies so many
hops out on a side (``walk``), whether it takes a newcomer's join itself (``join``: this
engine never does, so the protocol's messages carry every join), and whether it may take an
outside call now (``check_idle``); ``busy`` holds the run open while work it applied is due.
Its ``agent_class`` is the agent the model builds. ``model.engine.waves`` is the other one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from model.protocol.agents import FormationAgent
from model.protocol.chain import chain_place
from model.protocol.state import Status

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.controller import Controller


class MessageEngine:
    """Every join, balance and switch carried by the protocol's messages (the reference engine)."""

    name: ClassVar[str] = "messages"
    agent_class: ClassVar[type[FormationAgent]] = FormationAgent

    def __init__(self, model: FormationModel) -> None:
        self.ledger = model.ledger
        self.busy = False  # work applied in bulk whose last message is not yet due

    def __str__(self) -> str:
        return self.name

    def __eq__(self, other: object) -> bool:
        """An engine compares equal to its name, as ``model.engine`` did when it was the name."""
        if isinstance(other, str):
            return other == self.name
        return other is self

    __hash__ = object.__hash__

    def check_idle(self, what: str) -> None:
        """Refuse an outside call the engine cannot take now (this one takes every call)."""

    def place_of(self, member: FormationAgent) -> tuple[str, int]:
        """A member's side (leader, left, right) and hops to the leader."""
        return chain_place(self.ledger.members, member)

    def walk(self, side: str, steps: int) -> FormationAgent:
        """The member ``steps`` hops from the leader on a side (or the end, if nearer)."""
        current = self.ledger.leader
        for _ in range(min(steps, len(self.ledger.members))):
            nxt = current.neighbour(side)
            if nxt is None or nxt.SF is Status.FREE:
                break
            current = nxt
        return current

    def give_orders(self, leader: FormationAgent, orders: list, controller: Controller) -> None:
        """Hand the switch orders to the leader, which takes them at once if it can."""
        leader.orders.extend(orders)
        controller.run_internal(leader)

    def join(self, newcomer: FormationAgent, member: FormationAgent) -> bool:
        """Take the newcomer's join in bulk (True), or leave it to the messages (False)."""
        return False
