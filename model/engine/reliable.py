"""Message loss and its repair: stop-and-wait ARQ on every directed link, drawn at sending.

With a loss probability p > 0 every transmission of a message and every acknowledgement is
lost with probability p. The sender keeps one message outstanding per directed link and sends
it again every ``resend_timeout`` until an acknowledgement comes back; the receiver acts on the
first copy that arrives, drops duplicates and acknowledges every copy. The next message on the
link leaves once the previous one is acknowledged, so links stay first-in first-out. The whole
exchange of one message is drawn when it is sent (from the model's seeded generator), which
gives its delivery time; resends and acks are counted apart from the protocol's messages.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from model.protocol.state import NOT_MESSAGES

if TYPE_CHECKING:
    from mesa import Model

    from model.protocol.messages import Message

#: Losses at or above this make the expected number of tries per exchange unbounded in practice.
MAX_LOSS = 0.5
#: A sender gives up waiting for an ack and resends after this many mean latencies.
RESEND_FACTOR = 3.0


def check_loss(value: object) -> float:
    """A loss probability in [0, 0.5), or ValueError saying so."""
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or not 0.0 <= value < MAX_LOSS:
        raise ValueError(f"loss {value!r}: expected a probability >= 0 and < {MAX_LOSS:g}")
    return float(value)


class ReliableLinks:
    """Stop-and-wait ARQ per directed link: loss draws, resends, acks and delivery times."""

    def __init__(
        self, model: Model, loss: float, latency: Callable[[], float], mean_latency: float
    ) -> None:
        self._model = model
        self.loss = check_loss(loss)
        self._latency = latency
        self.resend_timeout = RESEND_FACTOR * mean_latency
        self._free_at: dict[tuple[int, int], float] = {}
        self.resends = 0
        self.acks = 0
        self.lost = 0

    def _lost(self) -> bool:
        lost = bool(self._model.rng.random() < self.loss)
        self.lost += lost
        return lost

    def due(self, message: Message, now: float, due: float) -> float:
        """When the message is first delivered (``due``: the loss-free time, kept for inputs)."""
        if message.signal in NOT_MESSAGES:
            return due
        link = (id(message.sender), id(message.receiver))
        start = max(now, self._free_at.get(link, now))
        first = math.inf  # first copy delivered
        acked = math.inf  # first ack back at the sender
        tries = 0
        while start + tries * self.resend_timeout < acked:
            sent = start + tries * self.resend_timeout
            tries += 1
            if self._lost():
                continue
            arrival = sent + self._latency()
            first = min(first, arrival)
            self.acks += 1
            if not self._lost():
                acked = min(acked, arrival + self._latency())
        self.resends += tries - 1
        self._free_at[link] = acked
        if len(self._free_at) > 4096:
            self._free_at = {k: v for k, v in self._free_at.items() if v > now}
        # FIFO holds by construction: this copy left after the previous message's ack came
        # back, which was after that message's delivery.
        return first
