"""When the formation is quiet: the one definition of rest that every part of a run asks.

A run is at rest when nothing can change any more without an outside event. That is four
nested levels, each the one before and more (docs/protocol.md section 8):

1. ``messages_quiet``: no message in flight and no switch order waiting for a leader;
   a member may relink (spatial heals), a join may be applied in bulk (wave engine), the next
   sequential arrival or a departure may be started.
2. ``protocol_quiet``: and no protocol move under way (``note_motion``) and no part holding
   the run open: scripted events still to come, a departure or heal, an applied wave still due.
3. ``quiet``: and the spatial mode's searchers, detours and obstacles idle too
   (``Model.quiescent``).
4. ``at_rest``: and no agent waiting on the protocol (deferred mail, a hold, a switch, orders,
   a split or relink, a newcomer not yet placed).

The parts register what they hold (``hold``), in the order ``why_not`` names them after the
messages in flight (the orders waiting for a leader are registered too: level 1 asks for them).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent


class Idle(Protocol):
    """Anything with an ``idle`` flag: the network."""

    @property
    def idle(self) -> bool:
        """True when nothing is in flight."""


@dataclass(frozen=True)
class Hold:
    """One part that may hold the run open: why, and whether it does now."""

    reason: Callable[[], str | None]  # None: it holds, but has nothing to say (level 3 only)
    holds: Callable[[], bool]
    protocol: bool = True  # False: below the protocol (spatial motion), level 3 only


class Rest:
    """The levels of quiet of one run, from the parts registered with it."""

    def __init__(
        self,
        clock: Callable[[], float],
        network: Idle,
        orders: Sequence[object],
        waiting_agents: Callable[[], list[FormationAgent]],
    ) -> None:
        self._clock = clock
        self.network = network  # whose messages in flight hold the run
        self._orders = orders  # switch orders given and not yet handed to a leader
        self._waiting_agents = waiting_agents
        self.motion_end = 0.0  # the protocol's moves under way end by then
        self._holds: list[Hold] = []

    def hold(
        self,
        reason: str | Callable[[], str | None],
        holds: Callable[[], bool],
        protocol: bool = True,
    ) -> None:
        """Register a part that holds the run open while ``holds()`` is true."""
        why = reason if callable(reason) else (lambda: reason)
        self._holds.append(Hold(why, holds, protocol))

    def note_motion(self, end: float) -> None:
        """A protocol action under way (a timed move, an applied wave) ends at this time."""
        self.motion_end = max(self.motion_end, end)

    def motion_reason(self) -> str:
        """The reason a protocol move gives for not being at rest."""
        return f"moves under way until t={self.motion_end:g}"

    def moving(self) -> bool:
        """A protocol move is still under way."""
        return self._clock() < self.motion_end

    def messages_quiet(self) -> bool:
        """Level 1: no message in flight and no switch order waiting for a leader."""
        return self.network.idle and not self._orders

    def nobody_waiting(self, agents: Iterable[FormationAgent] | None = None) -> bool:
        """No agent (of these, or of the run) waiting on the protocol: level 4's own term."""
        if agents is None:
            return not self._waiting_agents()
        return not any(a.waiting for a in agents)

    def protocol_quiet(self) -> bool:
        """Level 2: and no protocol move under way and no part holding the run open."""
        return (
            self.messages_quiet()
            and not self.moving()
            and not any(h.holds() for h in self._holds if h.protocol)
        )

    def quiet(self) -> bool:
        """Level 3: and the parts below the protocol (spatial motion) idle too."""
        # (asked every tick: the common answer, a message in flight, comes first and cheap)
        return (
            self.network.idle
            and not self._orders
            and self._clock() >= self.motion_end
            and not any(h.holds() for h in self._holds)
        )

    def at_rest(self) -> bool:
        """Level 4: and no agent waiting on the protocol."""
        return self.quiet() and self.nobody_waiting()

    def why_not(self) -> str | None:
        """Why the run is not at rest, in one line (the first part that holds it); None at rest."""
        if self.at_rest():
            return None
        if not self.network.idle:
            return "messages in flight"
        for protocol in (True, False):
            for hold in self._holds:
                if hold.protocol is protocol and hold.holds():
                    reason = hold.reason()
                    if reason is not None:
                        return reason
            if protocol and self.moving():
                return self.motion_reason()
        stuck = sorted(a.unique_id for a in self._waiting_agents())
        return f"agents {stuck} still waiting on the protocol"
