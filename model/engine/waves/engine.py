"""The wave engine's strategy: when a join may be applied at once, and the hooks the model calls.

A join is applied in bulk when the formation is quiet (no message in flight, no order waiting,
the leader free to count it), its plan is a plain one, and no other event (arrival, switch,
delivery) falls before its last message is due; otherwise the engine releases its lazy state
and the per-message path carries the join, exactly as ``engine="messages"`` would.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from model.engine.mesa_compat import StepTick, peek_ahead
from model.engine.messages import MessageEngine
from model.engine.waves.agent import WaveAgent
from model.engine.waves.apply import apply_join
from model.engine.waves.plan import plan_join
from model.engine.waves.store import ChainStore
from model.protocol.state import Status

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.agents import FormationAgent

LEFT = "left"


class WaveEngine(MessageEngine):
    """Applies non-overlapping joins and their balances in bulk, counting every message."""

    name: ClassVar[str] = "waves"
    agent_class: ClassVar[type[FormationAgent]] = WaveAgent

    def __init__(self, model: FormationModel) -> None:
        super().__init__(model)
        self.model = model
        self.store = ChainStore()
        self.end_time = 0.0
        self.episodes = 0
        self.fallbacks = 0
        self._tick = StepTick(model)
        self._stamp: tuple = ()
        self._end_event = None
        self._walked: tuple[FormationAgent | None, int] = (None, -1)

    @property
    def owns(self) -> bool:
        """Offsets and received counts live in the engine's arrays, not in the agents."""
        return self.store.owns

    # --- ownership of the lazy state ------------------------------------------------------
    def _stamp_now(self) -> tuple:
        m = self.model
        ledger = self.ledger
        return (
            m.network.total,
            ledger.switch_orders,
            ledger.balance_maneuvers,
            len(ledger.members),
        )

    def _fresh(self) -> bool:
        """True when the arrays describe the formation as it is (nothing ran since)."""
        if self.store.owns and self._stamp != self._stamp_now():
            self.release()
        return self.store.owns

    def release(self) -> None:
        """Write the lazy offsets and message counts back into the agents and the network."""
        self.store.release(self.model.network.receiver_counts)

    # --- the engine's interface -------------------------------------------------------------
    def walk(self, side: str, steps: int) -> FormationAgent:
        """The member ``steps`` from the leader on a side, read off the chain when it is fresh."""
        if self.busy or not self._fresh():
            return super().walk(side, steps)
        store = self.store
        if side == LEFT:
            index = store.c - min(steps, store.c - store.lo)
        else:
            index = store.c + min(steps, store.hi - 1 - store.c)
        found = store.at(index)
        self._walked = (found, index)
        return found if found is not None else super().walk(side, steps)

    def place_of(self, member: FormationAgent) -> tuple[str, int]:
        """A member's side and hops to the leader, read off the chain when it is fresh."""
        if self.busy or not self._fresh():
            return super().place_of(member)
        store = self.store
        walked, index = self._walked
        if walked is not member or store.at(index) is not member:
            index = store.index(member)
            if index < 0:
                return super().place_of(member)
            self._walked = (member, index)
        if index == store.c:
            return ("leader", 0)
        return ("left" if index < store.c else "right", abs(index - store.c))

    def check_idle(self, what: str) -> None:
        """Refuse an outside call while an applied episode is still in flight."""
        if self.busy:
            raise ValueError(
                f"{what} at t={self.model.time:g} while engine 'waves' has a join in flight "
                f"until t={self.end_time:g}: give it as a scenario event or use engine 'messages'"
            )

    def join(self, newcomer: FormationAgent, member: FormationAgent) -> bool:
        """Apply the newcomer's join in bulk if nothing overlaps it; False: send messages."""
        self.check_idle("a join")
        walked, self._walked = self._walked, (None, -1)  # where walk() found the member
        model = self.model
        leader = self.ledger.leader
        quiet = (
            isinstance(newcomer, WaveAgent)  # (another agent's offset the arrays cannot keep)
            and model.rest.messages_quiet()
            and leader.is_leader
            and leader.ready
            and not leader.switching
            and not leader.held
            and not leader.orders
            and member.SF is Status.IN_FORMATION
        )
        if quiet and not self._fresh():
            if not all(isinstance(m, WaveAgent) for m in self.ledger.members):
                quiet = False
            else:
                self.store.load(leader, room=2 * (model.n_arrivals + 2) + 8)
        plan = (
            plan_join(self.store, member, walked, leader, model.time, model.latency)
            if quiet
            else None
        )
        if plan is None or not self._clear_until(plan.end_time):
            self.fallbacks += 1
            self.release()
            return False
        apply_join(
            self.store, plan, newcomer, member, self.ledger, model.controller.fired_counts,
            model.network,
        )  # fmt: skip
        self.episodes += 1
        self._stamp = self._stamp_now()
        self.busy = True
        self.end_time = plan.end_time
        model.rest.note_motion(self.end_time)  # the next sequential arrival waits for it
        self._end_event = model.schedule_event(self._finish, at=self.end_time)
        return True

    # --- tick skipping: nothing else may fall inside an applied episode ----------------------
    def _clear_until(self, end: float) -> bool:
        """True when no other Mesa event (arrival, switch, delivery) falls before ``end``."""
        model = self.model
        next_event = model.timeline.next_time()
        if next_event is not None and next_event <= end:
            return False
        try:
            ahead = peek_ahead(model, 2)
        except IndexError:
            return True
        tick = self._tick.current()
        return all(e.time > end for e in ahead if e is not tick)

    def _finish(self) -> None:
        """The last message of the applied episode is due now."""
        model = self.model
        self.busy = False
        self._end_event = None
        model.network.last_delivery = model.time
        model.after_batch()
