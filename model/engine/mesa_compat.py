"""Every private name of Mesa 3.5.1 this package uses, in one place (``../shared/MESA-NOTES.md``).

The event loop (``eventloop.py``) runs Mesa's clock, event list and step tick inline, the
network keeps its delivery event virtual while that loop runs, and the wave engine looks ahead
in the event list. Each needs a piece of Mesa that has no public name; they reach it through
the functions here, so that a Mesa upgrade is checked against this file alone. Beyond these,
``FormationModel`` overrides the one hook ``Model._advance_time``.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from heapq import heappop
from operator import attrgetter
from typing import TYPE_CHECKING

from mesa.experimental.mesa_signals import ObservableSignals
from mesa.model import _mesa_logger
from mesa.time.events import Event, Priority

if TYPE_CHECKING:
    from mesa import DataCollector, Model

#: Mesa's counter of event creation ids (the tie-breaker of equal time and priority).
EVENT_IDS = Event._ids
#: The step tick's priority and a scheduled event's, as (time, priority, id) sort them.
TICK = Priority.HIGH.value
DEFAULT = Priority.DEFAULT.value
#: Mesa's logger (it logs every step at INFO).
mesa_logger = _mesa_logger
#: ``model.time`` without the observable's descriptor (a C call: read on every message sent).
time_of: Callable[[Model], float] = attrgetter("_time")


def time_setter(model: Model) -> Callable[[float], None]:
    """Set the clock as ``Observable.__set__`` does when no one listens to it (a C call)."""
    return partial(setattr, model, "_time")


def time_is_observed(model: Model) -> bool:
    """True when someone subscribed to changes of ``model.time`` (``model.observe``)."""
    return model._has_subscribers("time", ObservableSignals.CHANGED)


def event_heap(model: Model) -> list[Event]:
    """Mesa's event list as the heap it is (the loop pops it in place)."""
    return model._event_list._events


def add_event(model: Model, event: Event) -> None:
    """Put an event built by hand (with a chosen creation id) into Mesa's event list."""
    model._event_list.add_event(event)


def drop_canceled(heap: list[Event]) -> Event | None:
    """Pop canceled events off the heap's head; the first live event, or None."""
    while heap and heap[0]._canceled:
        heappop(heap)
    return heap[0] if heap else None


def peek_ahead(model: Model, k: int) -> list[Event]:
    """The next k live events of Mesa's list (IndexError when it is empty)."""
    return model._event_list.peek_ahead(k)


def collect_row(collector: DataCollector, time: float, values: dict[str, object]) -> None:
    """Append one row of model values as ``DataCollector.collect`` would have at ``time``."""
    if hasattr(collector, "_collection_steps"):
        collector._collection_steps.append(time)
    for var in collector.model_vars:
        collector.model_vars[var].append(values[var])


def user_step(model: Model) -> Callable[[], None]:
    """The model's own ``step`` as Mesa's tick calls it."""
    return model._user_step


class StepTick:
    """Mesa's default schedule (the ``step()`` every time unit), as the event loop drives it."""

    def __init__(self, model: Model) -> None:
        self._gen = model._default_schedule

    @property
    def interval(self) -> float | None:
        """The tick's fixed interval (None when it is a callable)."""
        interval = self._gen.schedule.interval
        return None if callable(interval) else interval

    def next_interval(self) -> float:
        """The interval to the next tick (for a callable interval)."""
        return self._gen._get_interval()

    def count(self, k: int = 1) -> None:
        """Count k ticks as run (``model.steps`` is counted apart)."""
        self._gen._execution_count += k

    def current(self) -> Event | None:
        """The tick's pending event in Mesa's list, if any."""
        return self._gen._current_event

    def take(self) -> tuple[float, int] | None:
        """Take the pending tick out of Mesa's list; its (time, creation id), or None."""
        gen = self._gen
        current = gen._current_event
        if not (gen._active and not gen._paused and current is not None):
            return None
        current.cancel()
        gen._current_event = None
        gen._paused = True
        return current.time, current.unique_id

    def give_back(self, time: float, unique_id: int) -> None:
        """Put the tick back into Mesa's list at this time, with its creation id."""
        gen = self._gen
        gen._paused = False
        gen._schedule_next(time)
        gen._current_event.unique_id = unique_id
