"""The dispatcher: finds the row of the rule table that fires for a message and runs it."""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Callable
from typing import TYPE_CHECKING

from model.protocol.actions import PREDICATES, Context
from model.protocol.compiled import SELECT_ALL, SELECT_UNBLOCKED, CompiledRule
from model.protocol.messages import Message, Payload
from model.protocol.rules import TABLE, Rule
from model.protocol.state import Signal, Status

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger

INTERNAL_CAUSE = ("internal", -1)
MAX_INTERNAL_FIRINGS = 32
IN_FORMATION = Status.IN_FORMATION


class ProtocolError(RuntimeError):
    """No row of the table fires for a message: a gap in the rules, never a user error."""


def _compile(rule: Rule) -> tuple[tuple, tuple]:
    when = tuple(
        (name, wanted, isinstance(wanted, frozenset)) for name, wanted in rule.when.items()
    )
    conds = tuple((PREDICATES[c.lstrip("!")], c.startswith("!")) for c in rule.conds)
    return when, conds


_COMPILED: dict[int, tuple[tuple, tuple]] = {id(rule): _compile(rule) for rule in TABLE}


def guard_holds(rule: Rule, agent: FormationAgent, msg: Message) -> bool:
    """True when the agent's state and the message satisfy the row's guard."""
    when, conds = _COMPILED[id(rule)]
    for name, wanted, is_set in when:
        value = getattr(agent, name)
        if (value not in wanted) if is_set else (value is not wanted):
            return False
    return all(predicate(agent, msg) != negate for predicate, negate in conds)


def select(agent: FormationAgent, msg: Message) -> Rule | None:
    """The first row, in table order, whose signal and guard match."""
    compiled = _select(agent, msg)
    return None if compiled is None else compiled.rule


def _select(agent: FormationAgent, msg: Message) -> CompiledRule | None:
    """The first matching row, compiled (``model.protocol.compiled``)."""
    if (
        agent.SF is IN_FORMATION
        and agent.busy_with is None
        and agent.pending_side is None
        and not agent.held
    ):
        return SELECT_UNBLOCKED[msg.signal](agent, msg)
    return SELECT_ALL[msg.signal](agent, msg)


def _blocking(agent: FormationAgent) -> tuple:
    """What the deferral rows look at: mail is retried only when it changes."""
    return (agent.SF, agent.pending_side, agent.busy_with, agent.held)


class Controller:
    """Runs the rule table for every agent: one controller, the same for all (section 3.3.2)."""

    def __init__(
        self, send: Callable[[Message], None], ledger: Ledger, balance_first: bool = False
    ) -> None:
        self.send = send  # puts a message in flight (the engine's network)
        self.ledger = ledger  # where the rules' actions record joins, balances, switches
        # a leader freed from a splice starts a balance that has come due before it takes
        # the newcomers it kept (docs/protocol.md section 10); else they go first
        self.balance_first = balance_first
        # Firings by row label, written on the hot path (see Network.signal_counts).
        self.fired_counts: defaultdict[str, int] = defaultdict(int)

    @property
    def fired(self) -> Counter[str]:
        """Firings by row label (a copy)."""
        return Counter(self.fired_counts)

    def deliver(self, msg: Message) -> None:
        """A message reaches its receiver: fire its row, then any mail it was keeping."""
        agent = msg.receiver
        before = (agent.SF, agent.pending_side, agent.busy_with, agent.held)  # _blocking(agent)
        if self.fire(agent, msg) and agent.deferred and _blocking(agent) != before:
            if self.balance_first and agent.is_leader:
                self.run_internal(agent)
            self._drain(agent)
        if agent.is_leader:
            self.run_internal(agent)

    def fire(self, agent: FormationAgent, msg: Message) -> bool:
        """Fire the matching row; False if the row only deferred the message."""
        rule = _select(agent, msg)
        if rule is None:
            raise ProtocolError(
                f"no rule for {msg.signal} at agent {agent.unique_id} "
                f"(SF={agent.SF}, R={agent.R}, A={agent.A}, RN={agent.RN}, F={agent.F}, "
                f"B={agent.B}) from {None if msg.sender is None else msg.sender.unique_id}"
            )
        return rule.fire(self, agent, msg)  # generated from the row (model.compiled)

    def run_internal(self, agent: FormationAgent) -> None:
        """Fire the leader's internal rows (input signal None) until none applies."""
        # Each order takes at most three firings (hold, start, balance) before the next.
        for _ in range(MAX_INTERNAL_FIRINGS + 3 * len(agent.orders)):
            if not agent.is_leader:
                return
            msg = Message(Signal.NONE, None, agent, INTERNAL_CAUSE, Payload())
            if _select(agent, msg) is None:
                return
            before = _blocking(agent)
            self.fire(agent, msg)
            if agent.deferred and _blocking(agent) != before:
                self._drain(agent)
        raise ProtocolError(f"internal rows of agent {agent.unique_id} do not settle")

    def _drain(self, agent: FormationAgent) -> None:
        """Retry kept mail in arrival order, again as long as that unblocks more."""
        while agent.deferred:
            before = _blocking(agent)
            batch, agent.deferred = agent.deferred, []
            for msg in batch:
                if agent.idle:
                    return  # it dissolved: the rest of its mail is dropped (section 11)
                self.fire(agent, msg)
            if _blocking(agent) == before:
                return

    def _emit(self, ctx: Context, signal: Signal, dest: str) -> None:
        """Send an output to the agent itself (fired at once) or to both neighbours."""
        agent = ctx.agent
        if dest == "self":
            self.fire(agent, Message(signal, None, agent, ctx.cause, ctx.out))
            return
        payload_for = ctx.payload_for
        for receiver, key in ((agent.left_n, "left"), (agent.right_n, "right")):
            if receiver is None:
                continue
            payload = ctx.out
            if payload_for:
                payload = payload_for.get(key) or payload_for.get(dest) or payload
            self.send(Message(signal, agent, receiver, ctx.cause, payload))
