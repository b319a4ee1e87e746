"""The compiled engine: every message delivered one by one by a numba kernel over typed arrays.

Same order, same results as ``engine="messages"`` (docs/engines.md): the agents' state lives in
the arrays of ``state.KernelState``, the kernel generated from the rule table (``generate``)
delivers the messages, and the event loop lets it take every delivery instant that comes
before the next thing Python must run (a scripted event, the loop's stop).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np

from model.engine.compiled.kernel import kernel_module
from model.engine.compiled.layout import SIDE_NAMES, SIDES
from model.engine.compiled.network import CompiledNetwork
from model.engine.compiled.state import CompiledAgent, KernelState
from model.engine.messages import MessageEngine
from model.protocol.state import Formation, Signal

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.agents import FormationAgent

#: What the compiled engine does not cover yet, as the refusal names it.
LACKS = "message loss, failures, leaves, timed moves, traces, spatial mode or baselines"


def refuse(what: str) -> ValueError:
    """The one-line refusal of a keyword the compiled engine does not cover."""
    return ValueError(
        f"engine 'compiled' with {what}: the compiled engine covers scripted joins, balances, "
        f"hand-overs and switches only (not {LACKS}); use engine 'messages'"
    )


class CompiledEngine(MessageEngine):
    """Joins, balances and hand-overs, every message delivered by the compiled kernel."""

    name: ClassVar[str] = "compiled"
    agent_class: ClassVar[type[FormationAgent]] = CompiledAgent

    def __init__(self, model: FormationModel) -> None:
        super().__init__(model)
        self.model = model
        module = kernel_module()
        self.kernel = module.kernel
        self.grow = module.grow
        self._walk = module.walk
        self._chain_place = module.chain_place
        self._members = np.zeros(model.n_arrivals + 1, dtype=np.int64)
        self._known = 0  # members copied into _members so far
        self.state = KernelState(model.n_arrivals + 1, model.latency)
        model.network = CompiledNetwork(model, self.state, model.latency_model)

    def check_idle(self, what: str) -> None:
        """Refuse an outside call the kernel does not cover (a departure)."""
        if what.startswith("member_departs"):
            raise refuse(what)

    def _member_rows(self) -> int:
        """The members' rows in join order, brought up to date (joins only ever append)."""
        members = self.ledger.members
        if len(members) > len(self._members):
            grown = np.zeros(2 * len(members), dtype=np.int64)
            grown[: self._known] = self._members[: self._known]
            self._members = grown
        for k in range(self._known, len(members)):
            self._members[k] = members[k].kernel_row
        self._known = len(members)
        return self._known

    def walk(self, side: str, steps: int) -> FormationAgent:
        """The member ``steps`` hops from the leader on a side (or the end, if nearer)."""
        n = self._member_rows()
        slot = self._walk(self.state.G, self.ledger.leader.kernel_row, SIDES[side], steps, n)
        return self.state.agents[slot]

    def place_of(self, member: FormationAgent) -> tuple[str, int]:
        """A member's side (leader, left, right) and hops to the leader."""
        n = self._member_rows()
        side, hops = self._chain_place(self.state.G, self._members, n, member.kernel_row)
        if side == 2:
            return ("leader", 0)
        if side < 0:
            return ("unknown", -1)
        return (SIDE_NAMES[side], int(hops))

    def give_orders(self, leader: FormationAgent, orders: list, controller: object) -> None:
        """Hand the switch orders to the leader and run its internal rows, in the kernel."""
        row = leader.kernel_row
        self.state.give_orders(row, [list(Formation).index(f) for f in orders])
        self.model.network.run_internal(row)

    def join(self, newcomer: FormationAgent, member: FormationAgent) -> bool:
        """Start the newcomer's negotiation in the kernel (row b fires there): always True."""
        cause = ("join", newcomer.join_index)
        self.model.network.fire_now(
            newcomer.kernel_row, member.kernel_row, Signal.DISCOVERED, cause
        )
        return True
