"""The account the rules keep: members, who joined where and when, balances, switches, the leader.

Actions record through it (``Context.ledger``); the model and its components read it. Others
learn of a join through ``on_join`` (spatial mode times its rejoins there).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from model.protocol.state import Signal, Status

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent
    from model.protocol.messages import Message

#: What the data collector reports at each step, in this order (then ``time_to_rest``): the
#: model's reporters, and the compiled engine's data rows, which its kernel writes from the
#: counters that keep the same values (``model.engine.compiled.layout.COUNTER_OF``).
REPORTED = (
    "members", "messages_total", "balance_maneuvers", "leader_reassignments", "switches",
    "joins_left", "joins_right",
)  # fmt: skip
#: The ledger's tallies, in this order: both engines keep them (the compiled one in counters).
TALLIES = (
    "balance_maneuvers", "leader_reassignments", "switches", "joins_left", "joins_right",
    "switch_orders",
)  # fmt: skip

MET_ROLE = {
    Signal.ANSWER_B: "leader",
    Signal.ANSWER_C: "right_follower",
    Signal.ANSWER_D: "left_follower",
}


class Ledger:
    """Joins, balance maneuvers, leader reassignments and switches, as the rules report them."""

    def __init__(self, clock: Callable[[], float]) -> None:
        self._clock = clock
        self.leader: FormationAgent = None  # type: ignore[assignment]  # (until ``found``)
        self.members: list[FormationAgent] = []
        self.arrivals = 0  # free agents that have met the formation so far
        self.joins: dict[int, dict[str, Any]] = {}
        self.joins_left = 0
        self.joins_right = 0
        self.balance_maneuvers = 0
        self.leader_reassignments = 0
        self.switch_orders = 0
        self.switches = 0
        self.on_join: list[Callable[[FormationAgent], None]] = []
        self.on_dissolve: list[Callable[[FormationAgent, bool], None]] = []

    def found(self, leader: FormationAgent) -> None:
        """The formation begins: its first member, the initial leader."""
        self.leader = leader
        self.members = [leader]

    def record_join(self, agent: FormationAgent, answer: Message) -> None:
        """A newcomer has taken its place (rows f, g, h)."""
        side = "left" if answer.signal is Signal.ANSWER_D else "right"
        member = answer.sender
        if member is not None and member.SF is not Status.IN_FORMATION:
            # The member that answered has dissolved (or failed) since: the newcomer takes a
            # place in a piece that no longer stands, and that piece's Dissolve (or Silence)
            # undoes it. Said so, so that no record reads as a join into an empty formation.
            self.record_place(agent, side, MET_ROLE[answer.signal], void=True)
            return
        self.record_place(agent, side, MET_ROLE[answer.signal])

    def record_place(
        self, agent: FormationAgent, side: str, met_role: str, at: float | None = None, **extra: Any
    ) -> None:
        """A newcomer has taken its place on a side, having met a member of this role (at a time:
        the compiled engine records its joins after the kernel call that made them)."""
        self.joins[agent.join_index] = {
            "time": self._clock() if at is None else at,
            "arrival_time": agent.arrival_time,
            "size_before": len(self.members),
            "met_role": met_role,
            "side": side,
            "met_side": agent.met[0],
            "met_index": agent.met[1],
            "balanced": False,
            **extra,
        }
        for listener in self.on_join:
            listener(agent)
        self.members.append(agent)
        if side == "left":
            self.joins_left += 1
        else:
            self.joins_right += 1

    def dissolve(self, agent: FormationAgent) -> None:
        """An agent leaves the formation (or its negotiation) to meet it again (x36-x41)."""
        member = agent in self.members
        if member:
            self.members.remove(agent)
        for listener in self.on_dissolve:
            listener(agent, member)

    def tallies(self) -> tuple[int, ...]:
        """The tallies, in the order of ``TALLIES``."""
        return tuple(getattr(self, name) for name in TALLIES)

    def set_tallies(self, values: tuple[int, ...]) -> None:
        """Set the tallies (the compiled engine's counters after a kernel call)."""
        for name, value in zip(TALLIES, values, strict=True):
            setattr(self, name, value)

    def mark_balanced(self, join_index: int) -> None:
        """The join the leader counted last started a balance (its record says so)."""
        record = self.joins.get(join_index)
        if record is not None:
            record["balanced"] = True

    def record_balance(self, leader: FormationAgent) -> tuple[str, int]:
        """The leader starts a balance maneuver and hands its role on; the maneuver's cause."""
        self.mark_balanced(leader.last_counted_join)
        leader.last_counted_join = -1
        self.balance_maneuvers += 1
        self.leader_reassignments += 1
        return ("balance", self.balance_maneuvers - 1)

    def note_new_leader(self, agent: FormationAgent) -> None:
        """An agent has taken the leader role handed over by a balance (rows u, w)."""
        self.leader = agent

    def note_takeover(self, agent: FormationAgent) -> None:
        """A first follower has taken a gone leader's role (heal rows x25, x26, x28)."""
        self.leader = agent
        self.leader_reassignments += 1

    def record_switch_order(self, leader: FormationAgent) -> tuple[str, int]:
        """The leader takes a switch order and starts holding; the switch's cause."""
        self.switch_orders += 1
        return ("switch", self.switch_orders - 1)

    def record_switch_start(self, leader: FormationAgent) -> None:
        """The leader sends the switch wave."""
        self.switches += 1
