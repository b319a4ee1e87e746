"""Failures and graceful leaves: when they happen, beacon timeouts, and the account of each heal.

A failure or leave is requested by a scenario event, by the generated ``failures`` /
``leaves`` options or by ``FormationModel.member_departs``; it takes effect at the first moment
the formation is at rest with at least two members and no other heal open. A failed member stops
at once; its neighbours notice at the first missed beacon deadline and fire the heal rows
(``model/protocol/rules.py``, x21-x35). A leaving member fires its own row (x20) and tells
them. The heal is closed, its time and validity recorded, when the formation is at rest again.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from model.engine.clock import check_clock
from model.modes.script import DEPARTURE_TARGETS, Selector, check_number
from model.protocol.messages import Message, Payload
from model.protocol.state import Signal, Status
from model.world import invariants

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.agents import FormationAgent

KINDS = ("fail", "leave")


def check_beacons(period: Any, timeout: Any) -> tuple[float, float]:
    """beacon_period > 0 and beacon_timeout (default 2.5 periods) > it, or ValueError saying so."""
    period = float(check_clock(check_number(period, "beacon_period", strict=True), "beacon_period"))
    if timeout is None:
        timeout = 2.5 * period
    timeout = float(
        check_clock(check_number(timeout, "beacon_timeout", strict=True), "beacon_timeout")
    )
    if timeout <= period:
        raise ValueError(
            f"beacon_timeout {timeout!r}: expected more than beacon_period ({period:g}), "
            "or a member would be taken for silent between two beacons"
        )
    return period, timeout


def check_generated(failures: Any, leaves: Any, target: Any) -> None:
    """The generated failures and leaves options, or ValueError saying what is allowed."""
    check_number(failures, "failures", integer=True)
    check_number(leaves, "leaves", integer=True)
    if target not in DEPARTURE_TARGETS:
        raise ValueError(f"fail_target {target!r}: expected one of {', '.join(DEPARTURE_TARGETS)}")


def check_losses(removals: int, arrivals: int) -> None:
    """At least one member must remain: no more failures and leaves than arrivals."""
    if removals > arrivals:
        raise ValueError(
            f"{removals} failures and leaves for {arrivals} arrivals: the formation can lose "
            f"at most {arrivals} members (one must remain)"
        )


@dataclass
class Request:
    """A failure or leave waiting for its moment."""

    kind: str
    who: Selector | FormationAgent
    after_assembly: bool = False


class Failures:
    """Applies failures and leaves one at a time and keeps the account of every heal."""

    def __init__(self, model: FormationModel, beacon_period: float, beacon_timeout: float) -> None:
        self.model = model
        self.beacon_period = beacon_period
        self.beacon_timeout = beacon_timeout
        self.requests: deque[Request] = deque()
        self.gone: dict[int, float] = {}  # unique_id -> time it stopped beaconing
        self.heals: list[dict[str, Any]] = []
        self.counts = {"fail": 0, "leave": 0}
        self._open: dict[str, Any] | None = None
        self._notices: list[tuple[float, Message]] = []  # beacon timeouts still to fire
        self._check_scheduled = math.inf

    # --- state seen by the model ---------------------------------------------------------
    @property
    def healing(self) -> bool:
        """A heal is under way: other scripted events wait for it."""
        return self._open is not None

    @property
    def busy(self) -> bool:
        """A heal is under way or a failure or leave is still to happen."""
        return self._open is not None or bool(self.requests)

    def is_gone(self, agent: FormationAgent) -> bool:
        """The agent failed or left: it is no part of the formation any more."""
        return agent.unique_id in self.gone

    def request(
        self, kind: str, who: Selector | FormationAgent, after_assembly: bool = False
    ) -> None:
        """Queue a failure or leave; it happens at the next rest."""
        self.requests.append(Request(kind, who, after_assembly))
        self.model.running = True
        self.poll()

    def leave_now(self, agent: FormationAgent) -> bool:
        """Graceful leave of this member at once (a spatial timeout); False if a heal is open."""
        if self._open is not None or len(self.model.members) < 2:
            return False
        self._depart("leave", agent)
        return True

    def rejoin(self, agent: FormationAgent) -> None:
        """An agent that left meets the formation again: it is a newcomer like any other."""
        self.gone.pop(agent.unique_id, None)

    # --- when a departure may happen ----------------------------------------------------
    def _settled(self) -> bool:
        model = self.model
        return (
            self._open is None
            and model.rest.messages_quiet()
            and model.time >= self._moving_until()
            and model.rest.nobody_waiting()
            and len(model.members) >= 2
        )

    def _moving_until(self) -> float:
        """When every move ends: the protocol's, and in spatial mode the searchers' and detours'."""
        model = self.model
        spatial = model.spatial
        end = model.rest.motion_end
        return end if spatial is None else max(end, spatial.motion_end)

    def poll(self) -> None:
        """Close the open heal if the formation is at rest; then start the next departure."""
        if self._open is None and not self.requests:
            return  # the common case, after every delivery batch: nothing to do
        model = self.model
        # A heal closes on the protocol's state: messages, notices and its own timed moves.
        # Searchers and detours move below the protocol and never hold it open (section 10).
        if self._open is not None and not self._notices and model.network.idle:
            if model.rest.moving():
                self._schedule_check(model.rest.motion_end)
                return
            self._close()
        if not self.requests or not self._settled():
            moving_until = self._moving_until()
            if self.requests and model.time < moving_until:
                self._schedule_check(moving_until)
            return
        head = self.requests[0]
        if head.after_assembly and not model.timeline.assembled():
            return
        self.requests.popleft()
        agent = head.who if not isinstance(head.who, Selector) else model.resolve(head.who)
        if self.is_gone(agent) or agent.SF is not Status.IN_FORMATION:
            self.poll()
            return
        self._depart(head.kind, agent)

    def _schedule_check(self, at: float) -> None:
        if at < self._check_scheduled or self._check_scheduled <= self.model.time:
            self._check_scheduled = at
            self.model.schedule_event(self._checked, at=at)

    def _checked(self) -> None:
        self._check_scheduled = math.inf
        self.poll()

    # --- a departure ---------------------------------------------------------------------
    def _depart(self, kind: str, agent: FormationAgent) -> None:
        model = self.model
        now = model.time
        k = len(self.heals)
        self.counts[kind] += 1
        record: dict[str, Any] = {
            "kind": kind,
            "time": now,
            "agent": agent.unique_id,
            "role": str(agent.public_role),
            "size_before": len(model.members),
            "heal_time": None,
            "messages": 0,
            "valid": None,
        }
        self.heals.append(record)
        self._open = record
        self.gone[agent.unique_id] = now
        model.members.remove(agent)
        cause = ("heal", k)
        if kind == "leave":
            agent.sync_position()  # it stays where it is, a free agent again
            agent.offset, agent.world_pos = None, agent.position.copy()
            model.controller.deliver(Message(Signal.DEPART, None, agent, cause))
        else:
            self._schedule_silence(agent, cause)
            agent.SF = Status.FREE  # inert: it neither leads nor answers any more
            agent.left_n = agent.right_n = None
        model.timeline.last_run = max(model.timeline.last_run, now)
        self.poll()

    def _schedule_silence(self, agent: FormationAgent, cause: tuple[str, int]) -> None:
        """Each neighbour notices at the first beacon deadline missed after the failure."""
        period = self.beacon_period
        last_beacon = math.floor(self.model.time / period) * period
        deadline = last_beacon + self.beacon_timeout
        heard = Payload(ln=agent.left_n, rn=agent.right_n)  # its last beacon
        for neighbour in (agent.left_n, agent.right_n):
            if neighbour is None:
                continue
            self._notices.append(
                (deadline, Message(Signal.SILENCE, agent, neighbour, cause, heard.copy()))
            )
        if self._notices:
            self.model.schedule_event(self._notice_due, at=deadline)

    def _notice_due(self) -> None:
        """The beacon deadline has passed: the neighbours take the silent member for failed."""
        now = self.model.time
        due = [msg for t, msg in self._notices if t <= now]
        self._notices = [(t, msg) for t, msg in self._notices if t > now]
        for msg in due:
            if not self.is_gone(msg.receiver):
                self.model.controller.deliver(msg)
        self.poll()

    def _close(self) -> None:
        """The formation is at rest again: record the heal's time, cost and validity."""
        model = self.model
        record, self._open = self._open, None
        end = max(model.network.last_delivery, self._last_notice(record), model.rest.motion_end)
        record["heal_time"] = end - record["time"]
        record["messages"] = model.network.cause_counts.get(("heal", len(self.heals) - 1), 0)
        snap = model.snapshot()
        snap["at_rest"] = True  # quiescent now but for later scripted events
        if model.spatial is not None:  # detours and searches go on below the protocol
            snap = model.spatial.settled_view(snap)
        record["valid"] = not invariants.violations(snap)
        model.timeline.last_run = max(model.timeline.last_run, end)
        model.run_script()

    def _last_notice(self, record: dict[str, Any]) -> float:
        if record["kind"] == "leave":
            return record["time"]
        period = self.beacon_period
        return math.floor(record["time"] / period) * period + self.beacon_timeout

    # --- results -------------------------------------------------------------------------
    def beacons(self) -> int:
        """Beacons broadcast: one per period by every member while it is in, up to the rest."""
        model = self.model
        period = self.beacon_period
        now = model.time if model.running or model.time_to_rest is None else model.time_to_rest
        total = 0
        for agent in model.agents:
            if agent.join_index < 0:
                start = 0.0
            else:
                record = model.joins.get(agent.join_index)
                if record is None:
                    continue
                start = record["time"]
            end = self.gone.get(agent.unique_id, now)
            total += max(0, math.floor(end / period) - math.floor(start / period))
        return total

    def metrics(self) -> dict[str, Any]:
        """The failure, heal and resend metrics of the snapshot."""
        model = self.model
        times = [h["heal_time"] for h in self.heals if h["heal_time"] is not None]
        reliable = model.network.reliable
        return {
            "failures": self.counts["fail"],
            "leaves": self.counts["leave"],
            "heal_time": sum(times) / len(times) if times else None,
            "heal_time_max": max(times) if times else None,
            "heal_messages": sum(
                v for (kind, _), v in model.network.by_cause.items() if kind == "heal"
            ),
            "heals_valid": sum(1 for h in self.heals if h["valid"]),
            "resends": 0 if reliable is None else reliable.resends,
            "acks": 0 if reliable is None else reliable.acks,
            "beacons": self.beacons(),
        }
