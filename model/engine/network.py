"""Message delivery: latency, FIFO links, one event per delivery instant, message tallies."""

from __future__ import annotations

import itertools
import math
from collections import Counter, defaultdict
from collections.abc import Callable
from heapq import heappop, heappush
from typing import TYPE_CHECKING

from mesa.time.events import Event

from model.engine.mesa_compat import EVENT_IDS, add_event, time_of
from model.protocol.baselines.common import UNCOUNTED, BaselineSignal
from model.protocol.messages import Message
from model.protocol.state import NOT_MESSAGES, Signal

if TYPE_CHECKING:
    from mesa import Model

    from model.engine.reliable import ReliableLinks

LATENCY_MODELS = ("constant", "uniform", "exponential")
_NAMES = {signal: str(signal) for signal in (*Signal, *BaselineSignal)}  # (issue 16)
_NOT_COUNTED = NOT_MESSAGES | UNCOUNTED  # (issue 16: a baseline's own timers)


def make_latency_sampler(model: Model, latency: float, latency_model: str) -> Callable[[], float]:
    """A function drawing one message latency from the model's seeded rng."""
    if latency_model == "constant":
        return lambda: latency
    if latency_model == "uniform":
        return lambda: latency * (0.5 + model.rng.random())
    if latency_model == "exponential":
        floor = latency * 1e-3
        return lambda: max(floor, float(model.rng.exponential(latency)))
    raise ValueError(
        f"latency_model {latency_model!r}: expected one of {', '.join(LATENCY_MODELS)}"
    )


class Network:
    """Delivers messages after a latency, first-in first-out on every directed link.

    Messages wait in a heap of their own; Mesa's clock drives delivery through one event per
    distinct delivery time, so the model's time is Mesa's time. While the model's event loop runs
    (``model.event_loop``) that event is virtual: its time and Mesa creation id are kept here and
    the loop runs it in Mesa's order; otherwise it is a real event in Mesa's event list.
    """

    def __init__(
        self,
        model: Model,
        latency: Callable[[], float],
        deliver: Callable[[Message], None],
        after_batch: Callable[[], None],
        constant_latency: float | None = None,
    ) -> None:
        self._model = model
        self._latency = latency
        # With one latency for every message, a link's messages are due in the order sent:
        # FIFO holds without the per-link clock (which random latencies and resends need).
        self._constant = constant_latency
        self._deliver = deliver
        self._after_batch = after_batch
        self._queue: list[tuple[float, int, Message]] = []
        self._seq = itertools.count()
        self._link_clock: dict[tuple[int, int], float] = {}
        self._prune_at = 4096
        self._event: Event | None = None
        self.event_time = math.inf
        self.event_id = 0
        self._virtual = False
        self.total = 0
        # The counts, written on the hot path: a Counter's subscript costs about three times a
        # dict's (it is a Python subclass), so they are C defaultdicts, read through the
        # Counter views below (a defaultdict read would insert the key it misses).
        self.signal_counts: defaultdict[str, int] = defaultdict(int)
        self.cause_counts: defaultdict[tuple[str, int], int] = defaultdict(int)
        self.receiver_counts: defaultdict[int, int] = defaultdict(int)
        self.sender_counts: defaultdict[int, int] = defaultdict(int)  # (issue 31: the meter)
        self.last_delivery = 0.0
        self.trace: list[dict] | None = None
        self.reliable: ReliableLinks | None = None

    @property
    def by_signal(self) -> Counter[str]:
        """Messages sent, by signal name (a copy)."""
        return Counter(self.signal_counts)

    @property
    def by_cause(self) -> Counter[tuple[str, int]]:
        """Messages sent, by cause: ("join", k), ("balance", k), ... (a copy)."""
        return Counter(self.cause_counts)

    @property
    def received(self) -> Counter[int]:
        """Messages sent to each agent, by unique_id (a copy)."""
        return Counter(self.receiver_counts)

    @property
    def idle(self) -> bool:
        """True when no message is in flight."""
        return not self._queue

    def in_flight(self) -> list[tuple[Message, float]]:
        """Every message in flight with its delivery time (for drawing)."""
        return [(message, due) for due, _, message in self._queue]

    def send(self, message: Message) -> None:
        """Put a message in flight and count it."""
        now = time_of(self._model)
        message.sent_at = now
        sender = message.sender
        if sender is not None and sender.dead and message.receiver.unique_id in sender.dead:
            sender.lost_to.add(message.receiver.unique_id)  # (it knows: sent into the void)
        if self._constant is not None and self.reliable is None:
            due = now + self._constant
        else:
            link = (id(message.sender), id(message.receiver))
            due = max(now + self._latency(), self._link_clock.get(link, now))
            if self.reliable is not None:  # message loss and resend (model/engine/reliable.py)
                due = self.reliable.due(message, now, due)
            self._link_clock[link] = due
        heappush(self._queue, (due, next(self._seq), message))
        signal = message.signal
        if signal not in _NOT_COUNTED:
            self.total += 1
            self.signal_counts[_NAMES[signal]] += 1
            self.cause_counts[message.cause] += 1
            self.receiver_counts[message.receiver.unique_id] += 1
            if sender is not None:
                self.sender_counts[sender.unique_id] += 1
        if self.trace is not None:
            self.trace.append({**message.describe(), "due": due})
        if due < self.event_time:
            self._wake_at(due)

    def _wake_at(self, due: float) -> None:
        """(Re)schedule the delivery event, as a real Mesa event or a virtual one."""
        if self._event is not None:
            self._event.cancel()
            self._event = None
        self.event_time = due
        if self._virtual:
            self.event_id = next(EVENT_IDS)  # the id Mesa would give the event now
        else:
            self._event = self._model.schedule_event(self.deliver_due, at=due)

    def go_virtual(self) -> None:
        """The event loop runs deliveries now: keep the delivery event's time and id here."""
        if self._event is not None:
            self.event_id = self._event.unique_id
            self._event.cancel()
            self._event = None
        self._virtual = True

    def go_real(self) -> None:
        """Back to plain Mesa: the pending delivery becomes a real event with the same id."""
        self._virtual = False
        if self.event_time != math.inf:
            event = Event(self.event_time, self.deliver_due)
            event.unique_id = self.event_id
            add_event(self._model, event)
            self._event = event

    def deliver_due(self) -> None:
        """Deliver every message due now, in order, then schedule the next delivery."""
        self._event = None
        self.event_time = math.inf
        now = time_of(self._model)
        queue = self._queue
        if queue and queue[0][0] <= now:
            self.last_delivery = now
        deliver = self._deliver
        while queue and queue[0][0] <= now:
            deliver(heappop(queue)[2])
        # Messages sent while delivering may have scheduled a later event than the earliest
        # message still waiting: the next delivery is always at the head of the queue.
        if queue and queue[0][0] < self.event_time:
            self._wake_at(queue[0][0])
        if self._link_clock and len(self._link_clock) > self._prune_at:
            # A link whose last message is delivered constrains nothing: drop it. The next
            # prune waits until the table has doubled, so pruning stays O(1) per message.
            self._link_clock = {k: v for k, v in self._link_clock.items() if v > now}
            self._prune_at = max(4096, 2 * len(self._link_clock))
        self._after_batch()
