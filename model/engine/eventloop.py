"""The model's event loop: Mesa's clock and event list, with deliveries and ticks run inline.

Mesa 3.5.1 dispatches every event through a weak reference and a Python ``__lt__`` heap, and
its built-in ``step()`` tick is one more such event every time unit: for a protocol that
sends one message per hop per time unit that is most of the cost. This loop advances
``model.time`` exactly as ``Model._advance_time`` does, in the same order (time, priority,
creation id), over three sources: Mesa's own event list (scripted arrivals, anything
scheduled with ``schedule_event``), the network's next delivery instant (kept as a virtual
event with a real Mesa creation id) and the step tick (run inline, counted in
``model.steps``). Between advances both are handed back to Mesa as real events, so
``mesa.batch_run``, the app and ``schedule_event`` callers see an ordinary Mesa model.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from heapq import heappop
from time import perf_counter
from typing import TYPE_CHECKING

from model.engine.clock import first_at_or_after, ticks_before
from model.engine.mesa_compat import (
    DEFAULT,
    EVENT_IDS,
    TICK,
    StepTick,
    drop_canceled,
    event_heap,
    mesa_logger,
    time_is_observed,
    time_setter,
    user_step,
)
from model.protocol.controller import ProtocolError

if TYPE_CHECKING:
    from model.model import FormationModel

INFINITY = float("inf")
#: How many events may run at one instant before the run is taken for stuck there: far more
#: than any run asks (every arrival of a run may come at one instant: they are added).
SAME_INSTANT_LIMIT = 100_000
#: Events between two looks at the wall clock inside one time unit.
DEADLINE_EVERY = 1024


class StuckError(ProtocolError):
    """The clock stands: event after event at one instant, past any run's need (a livelock)."""


class EventLoop:
    """Runs a FormationModel's events in Mesa's order with the network and the tick inline."""

    def __init__(self, model: FormationModel, base_step: Callable[..., None]) -> None:
        self.model = model
        self.tick = StepTick(model)
        self.active = False
        self._tick_time = INFINITY
        self._tick_id = 0
        self.ticks_run = 0  # step ticks actually run (model.steps also counts those skipped)
        self.entries = 0  # times the loop took over Mesa's event list (each costs a hand-over)
        # A subclass's own step may subscribe to the clock or change the log level.
        self._user_step_code = type(model).step is not base_step

    def __enter__(self) -> EventLoop:
        """Take the step tick and the network's delivery event out of Mesa's event list."""
        model = self.model
        taken = self.tick.take()
        if taken is not None:
            self._tick_time, self._tick_id = taken
        else:
            self._tick_time = INFINITY
        model.network.go_virtual()
        self.active = True
        self.entries += 1
        return self

    def __exit__(self, *exc: object) -> None:
        """Give the tick and the pending delivery back to Mesa as real events."""
        model = self.model
        self.active = False
        model.network.go_real()
        if self._tick_time != INFINITY:
            self.tick.give_back(self._tick_time, self._tick_id)

    def advance(self, until: float) -> None:
        """Process every event due at or before ``until`` in Mesa's order, then set the time."""
        self._process(until, None, None)

    def run(self, horizon: Callable[[], float], deadline: float | None) -> bool:
        """Step the model while it runs and its time is below ``horizon()``, as ``step()`` does.

        Returns False when the wall-clock ``deadline`` (``time.perf_counter``) was passed.
        """
        model = self.model
        if not model.running or model.time >= horizon():
            return True
        return self._process(model.time + 1, horizon, deadline)

    def _process(
        self, until: float, horizon: Callable[[], float] | None, deadline: float | None
    ) -> bool:
        """Run events up to ``until`` (``_run``), then settle Mesa's count of ticks."""
        counted = [0]  # ticks run or skipped, handed to Mesa's count when the loop stops
        try:
            return self._run(until, horizon, deadline, counted)
        finally:
            self.tick.count(counted[0])

    def _run(
        self,
        until: float,
        horizon: Callable[[], float] | None,
        deadline: float | None,
        counted: list[int],
    ) -> bool:
        """Run events up to ``until``; with a horizon, go on one time unit at a time as ``run``.

        A tick that follows another with no event between them, before the model's next
        time-bound change (``FormationModel.idle_until``), sees what that one saw and does
        nothing: such ticks are counted (``model.steps``) without being run, and with a horizon
        the time units between such ticks are crossed at once (docs/protocol.md section 3).
        """
        model = self.model
        network = model.network
        mesa_events = event_heap(model)
        step = user_step(model)
        tick_gen = self.tick
        interval = tick_gen.interval
        set_time = time_setter(model)
        now = model.time
        observed = time_is_observed(model)
        log_steps = mesa_logger.isEnabledFor(logging.INFO)
        user_code = self._user_step_code
        # Ticks may be skipped only when nothing outside the model watches each one.
        skippable = interval == 1.0 and not (user_code or observed or log_steps)
        clean = False  # a tick has run and no event since: the next ticks would repeat it
        wake = INFINITY  # (when clean) the first time-bound change after that tick
        same = 0  # events run since the clock last moved
        same_limit = SAME_INSTANT_LIMIT + getattr(model, "n_arrivals", 0)
        while True:
            head = drop_canceled(mesa_events) if mesa_events else None
            head_time = INFINITY if head is None else head.time
            due = network.event_time
            tick = self._tick_time
            if clean and skippable and tick <= until:
                limit = min(head_time, due, wake)
                if tick < limit:  # every tick before the next change does nothing: count them
                    skipped, self._tick_time = ticks_before(tick, limit, until)
                    model.steps += skipped
                    counted[0] += skipped
                    self._tick_id = next(EVENT_IDS)
                    continue
            # The common cases first: the next delivery comes strictly before anything else,
            # or the tick does (it goes before a delivery at the same time: higher priority),
            # or nothing is due by ``until``.
            if due <= until and due < tick and due < head_time:
                kind, at = 2, due
            elif (
                tick <= until
                and tick <= due
                and (
                    tick < head_time
                    or (
                        tick == head_time
                        and (TICK, self._tick_id) < (head.priority, head.unique_id)
                    )
                )
            ):
                kind, at = 1, tick
            elif due > until and tick > until and head_time > until:
                if now != until:
                    model.time = now = until
                if horizon is None:
                    return True
                # Between two steps: what run_to_rest checked after each step() and before
                # the next.
                if deadline is not None and perf_counter() > deadline:
                    return False
                if not model.running:
                    return True
                limit = horizon()  # (asked once a step: nothing between two asks changes it)
                if now >= limit:
                    return True
                idle = clean and skippable
                until = self._next_stop(now, min(limit, head_time, due, wake), idle)
                continue
            else:  # the earliest of the three sources, by (time, priority, creation id)
                kind = 0
                best = (head_time, head.priority, head.unique_id) if head is not None else None
                if tick <= until:
                    key = (tick, TICK, self._tick_id)
                    if best is None or key < best:
                        kind, best = 1, key
                if due <= until:
                    key = (due, DEFAULT, network.event_id)
                    if best is None or key < best:
                        kind, best = 2, key
                at = best[0]  # (at or before until: something is, or the branch above ran)
            if now != at:
                now = at
                same = 0
                if observed:
                    model.time = at
                else:
                    set_time(at)
            else:
                same += 1
                if not same % DEADLINE_EVERY:
                    if same > same_limit:
                        raise StuckError(_stuck(now, same, kind, head))
                    if deadline is not None and perf_counter() > deadline:
                        return False
            if kind == 2:
                if skippable and getattr(network, "run_ahead", False):
                    # The compiled engine takes every delivery instant before the next thing
                    # this loop must run itself: Mesa's next event, or the stop it would reach
                    # (the first time unit at or past the horizon); it counts the ticks between.
                    stop = until
                    if horizon is not None:
                        target = horizon()
                        if until < target:
                            stop = first_at_or_after(until, target)[1]
                    head_after = head is not None and head.priority > DEFAULT
                    tick, ticks, run = network.deliver_ahead(
                        now, stop, head_time, head_after, self._tick_time
                    )
                    now = model.time
                    if horizon is not None and until < now:  # (the loop's step it reached)
                        until = first_at_or_after(until, now)[1]
                    if ticks:
                        model.steps += ticks
                        counted[0] += ticks
                        self.ticks_run += run
                        self._tick_time = tick
                        self._tick_id = next(EVENT_IDS)
                else:
                    network.deliver_due()
                clean = False
            elif kind == 1:  # Mesa's _do_step, and the generator scheduling the next tick
                model.steps += 1
                self.ticks_run += 1
                if log_steps:
                    mesa_logger.info(f"Step {model.steps} at time {now}")
                if user_code:  # (a step of its own may read Mesa's count: settle it first)
                    tick_gen.count(counted[0])
                    counted[0] = 0
                step()
                if user_code:
                    observed = time_is_observed(model)
                    log_steps = mesa_logger.isEnabledFor(logging.INFO)
                counted[0] += 1
                self._tick_time = now + (tick_gen.next_interval() if interval is None else interval)
                self._tick_id = next(EVENT_IDS)
                clean = True
                if skippable:  # (what a later tick may see that this one did not)
                    wake = model.idle_until()
            else:
                tick_gen.count(counted[0])  # (an event may read Mesa's tick count)
                counted[0] = 0
                heappop(mesa_events).execute()
                now = model.time  # (a callback may itself have moved the clock)
                observed = time_is_observed(model)  # (or subscribed to it)
                log_steps = mesa_logger.isEnabledFor(logging.INFO)
                skippable = interval == 1.0 and not (user_code or observed or log_steps)
                clean = False

    def _next_stop(self, now: float, change: float, idle: bool) -> float:
        """The next time unit at which run() must look again: at once, or past idle units.

        With ``idle`` (the last tick saw everything so far), no time unit before ``change``
        (the next event, time-bound change or the horizon) can differ from this one; the run
        then goes to the first unit at or after it.
        """
        if not idle:
            return now + 1
        _, stop = first_at_or_after(now, change)
        return stop if stop > now else now + 1


def _stuck(now: float, count: int, kind: int, head: object) -> str:
    """One line naming the instant a run is stuck at and what keeps running there."""
    what = {1: "the step tick", 2: "message deliveries"}.get(kind)
    if what is None:
        callback = getattr(head, "fn", None)
        fn = callback() if callable(callback) else None
        what = getattr(fn, "__qualname__", None) or repr(head)
    return (
        f"the run is stuck at model time {now!r}: {count} events at that one instant with the "
        f"clock standing (a livelock; the last: {what})"
    )
