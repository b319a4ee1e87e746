"""The scripted events still to come: arrivals, switch orders, failures and leaves, in time order.

The timeline holds the script (``ScriptEvent`` in time order), the sequential arrivals that get
their time only once the formation is quiet, and the switch orders given but not yet handed to
a leader. The model runs what is due (``FormationModel.run_script``); this keeps the account.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable

from model.modes.script import ScriptEvent, Selector
from model.protocol.state import Formation


class Timeline:
    """The script of one run, the arrivals still waiting for their time, the orders waiting."""

    def __init__(
        self, events: Iterable[ScriptEvent], waiting: Iterable[Selector], formation: Formation
    ) -> None:
        self.events: deque[ScriptEvent] = deque(events)
        self.waiting: deque[Selector] = deque(waiting)  # sequential arrivals, in order
        self.orders: list[Formation] = []  # switch orders given, not yet handed to a leader
        self.ordered_formation = formation  # the shape of the last order given so far
        self.orders_given = 0  # switch orders given so far (scripted or by a call)
        self.next_arrival_due = False  # a sequential arrival has been given its time
        self.last_run = 0.0  # the last time a scripted event or a heal ran (time to rest)
        self.last_scripted = 0.0  # the last scripted event or call (the horizon's base)

    @property
    def busy(self) -> bool:
        """Scripted events or sequential arrivals still to come."""
        return bool(self.events) or bool(self.waiting)

    def assembled(self) -> bool:
        """Every arrival has happened (the generated failures and leaves wait for it)."""
        return not self.waiting and not any(e.arrive for e in self.events)

    def next_time(self) -> float | None:
        """When the next scripted event is due (None: none is)."""
        return self.events[0].t if self.events else None

    def last_time(self) -> float:
        """When the last scripted event is due (0 when none is left)."""
        return self.events[-1].t if self.events else 0.0

    def due(self, now: float) -> ScriptEvent | None:
        """Take the next event due by now, if any, and note the time it ran."""
        if not self.events or self.events[0].t > now:
            return None
        self.last_run = self.last_scripted = now
        return self.events.popleft()

    def insert(self, event: ScriptEvent) -> None:
        """File an event after every event due no later than it."""
        index = next((i for i, e in enumerate(self.events) if e.t > event.t), len(self.events))
        self.events.insert(index, event)

    def order(self, formation: Formation) -> None:
        """A switch order is given: it waits until a leader takes it."""
        self.ordered_formation = formation
        self.orders.append(formation)
        self.orders_given += 1

    def later_switches(self) -> list[ScriptEvent]:
        """The switch orders still scripted."""
        return [e for e in self.events if e.switch is not None]
