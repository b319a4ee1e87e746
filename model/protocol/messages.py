"""A message between agents: the signal plus the values the thesis's rows carry."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from model.protocol.state import Formation, Signal

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent

#: What a message is accounted to: ("join", k), ("balance", k) or ("switch", k).
Cause = tuple[str, int]


@dataclass(slots=True)
class Payload:
    """Values carried by a message; the rule actions of Table 3.1 read and grow them."""

    a: float = 0.0  # A: wait or forward distance, units of d
    b: float = 0.0  # B: sideways distance, units of d
    c: int = 0  # C: hop counter
    i_left: int = 0  # column entry: left followers passed so far
    i_right: int = 0  # column entry: right followers passed so far
    counted: bool = False  # forward waves: a leader has counted this join
    side: str = ""  # COUNT: the side of the join being counted
    ln: FormationAgent | None = None  # a left-neighbour address (LNLN)
    rn: FormationAgent | None = None  # a right-neighbour address (RNRN)
    address: FormationAgent | None = None  # another carried address (newcomer, successor)
    offset: tuple[float, float] | None = None  # the answering member's position
    imbalance: int = 0  # balance: the left-minus-right count handed to the new leader
    formation: Formation | None = None  # answer: the formation being performed (F)
    first: bool = False  # a newcomer's own wave on its first hop (never copied on)
    clean: bool = True  # a notice: the gone member was steady and nothing was lost between
    fits: tuple[float, float] | None = None  # Close: where the sender now sits
    epoch: int = 0  # the last leader census the join's member had seen (section 11)

    def copy(self) -> Payload:
        """A shallow copy to grow and send on (``first`` is not carried on)."""
        return Payload(
            a=self.a,
            b=self.b,
            c=self.c,
            i_left=self.i_left,
            i_right=self.i_right,
            counted=self.counted,
            side=self.side,
            ln=self.ln,
            rn=self.rn,
            address=self.address,
            offset=self.offset,
            imbalance=self.imbalance,
            formation=self.formation,
            epoch=self.epoch,
        )


@dataclass(slots=True)
class Message:
    """One message in flight from sender to receiver."""

    signal: Signal
    sender: FormationAgent | None
    receiver: FormationAgent
    cause: Cause
    payload: Payload = field(default_factory=Payload)
    sent_at: float = 0.0

    def describe(self) -> dict[str, Any]:
        """A JSON-ready record of the message for traces."""
        return {
            "signal": str(self.signal),
            "from": None if self.sender is None else self.sender.unique_id,
            "to": self.receiver.unique_id,
            "cause": list(self.cause),
            "sent_at": self.sent_at,
        }
