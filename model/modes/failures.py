"""Failures and graceful leaves: when they strike, beacon timeouts, and the account of each heal.

A failure or leave comes from a scenario event, ``member_fails`` / ``member_departs``, or the
generated ``failures`` / ``leaves`` (``fail_at``): it strikes at its time, whatever is in
flight, except the generated ones with ``fail_at="rest"``, which wait for the assembled
formation to be at rest. A failed member stops at once; every agent relying on it notices at
the first missed beacon deadline and fires the heal rows (``model/protocol/rules.py``: the
local heal x21-x35 where nothing was half done or lost, else the dissolve rows x36-x41). A
leaving member fires its own row (x20, or x39). Dissolved agents meet the formation again here
(``_rejoin``). The heals are closed, their time and validity recorded, at the next rest.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from model.engine.clock import check_clock, instants_at_or_before, last_instant, next_instant
from model.modes.script import DEPARTURE_TARGETS, Selector, check_number
from model.protocol.messages import Message, Payload
from model.protocol.state import Alignment, Balance, NeighbourRole, Role, Signal, Status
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
    at_rest: bool = True  # wait for the formation to be at rest (else: strike at once)


def assembly_window(arrival_times: list[float], n_agents: int, latency: float) -> float:
    """Over what time ``fail_at="assembly"`` draws its faults: the last arrival plus n waves."""
    return max(arrival_times, default=0.0) + n_agents * latency


class Failures:
    """Applies failures and leaves and keeps the account of every heal (section 11).

    A request ``at_rest`` waits for the formation to be at rest with no heal open (the
    generated failures with ``fail_at="rest"``); every other one strikes at its time, whatever
    is in flight. A struck member stops at once; mail to it is lost, and its sender learns so
    from the beacons. Each neighbour, and every agent waiting on it, notices at the first
    beacon deadline missed: where its own state and the link were clean it heals locally (the
    rows x20-x35); elsewhere its piece dissolves (x36-x41), and the dissolved agents meet the
    formation again (a new one, founded by the first of them, when none is left).
    """

    def __init__(self, model: FormationModel, beacon_period: float, beacon_timeout: float) -> None:
        self.model = model
        self.beacon_period = beacon_period
        self.beacon_timeout = beacon_timeout
        self.requests: deque[Request] = deque()
        self.gone: dict[int, float] = {}  # unique_id -> time it stopped beaconing
        self.last_beacon: dict[int, Payload] = {}  # a failed member's last beacon
        self.heals: list[dict[str, Any]] = []
        self.counts = {"fail": 0, "leave": 0}
        self.free_failures = 0  # newcomers that failed before their place was settled
        self.dissolved = 0  # members that dissolved (their piece could not heal locally)
        self.reseeds = 0  # times the dissolved agents founded the formation anew
        self.orders_by_reseed = 0  # switch orders no wave carried out: a reseed took their shape
        self.rejoins: set[int] = set()  # join indices of dissolved agents meeting it again
        self.pool: list[FormationAgent] = []  # dissolved agents waiting to meet the formation
        self._open: list[dict[str, Any]] = []
        self._notices: list[tuple[float, FormationAgent, tuple[str, int]]] = []
        self._check_scheduled = math.inf
        self._watch_at = math.inf
        # (listener, gone) -> whether the listener linked to the gone one on its left and on
        # its right when it noticed it: a link made since is a bridge that must notice again
        self._noticed_links: dict[tuple[int, int], tuple[bool, bool]] = {}
        self._told: dict[int, set[int]] = {}  # a leaver's id -> the neighbours its Leave tells
        self.touched: set[FormationAgent] = set()  # mail receivers since the last look (heals)
        model.ledger.on_dissolve.append(self._dissolved)

    # --- state seen by the model ---------------------------------------------------------
    @property
    def healing(self) -> bool:
        """A heal is under way (sequential arrivals and at-rest departures wait for it)."""
        return bool(self._open)

    @property
    def busy(self) -> bool:
        """A heal is under way, a failure or leave is still to happen, an agent to rejoin, or
        a beacon instant due at which an agent relying on a lost one notices."""
        return bool(
            self._open or self.requests or self.pool or self._notices or self._watch_at < math.inf
        )

    @property
    def open_heals(self) -> list[dict[str, Any]]:
        """The heal records not closed yet (a copy)."""
        return list(self._open)

    @property
    def notices_due(self) -> list[tuple[float, FormationAgent, tuple[str, int]]]:
        """The beacon deadlines still to come: (time, failed agent, cause), a copy."""
        return list(self._notices)

    @property
    def timers(self) -> tuple[float, float]:
        """When the next poll and the next beacon-instant watch are scheduled (inf: none)."""
        return self._check_scheduled, self._watch_at

    @property
    def told(self) -> dict[int, set[int]]:
        """A leaver's id -> the neighbours its Leave tells (a copy)."""
        return {k: set(v) for k, v in self._told.items()}

    @property
    def noticed_links(self) -> dict[tuple[int, int], tuple[bool, bool]]:
        """(listener, gone) -> its links to the gone one, left and right, when it noticed (a
        copy)."""
        return dict(self._noticed_links)

    def schedule_state(self) -> dict[str, Any]:
        """What the explorer saves besides the public account: open heals, timers, notices."""
        return {
            "open": [self.heals.index(r) for r in self._open],
            "notices": list(self._notices),
            "check": self._check_scheduled,
            "watch": self._watch_at,
            "told": self.told,
            "touched": set(self.touched),
            "noticed_links": self.noticed_links,
        }

    def restore_schedule_state(self, state: dict[str, Any]) -> None:
        """Restore what ``schedule_state`` saved (after ``heals`` is restored)."""
        self._open = [self.heals[i] for i in state["open"]]
        self._notices = list(state["notices"])
        self._check_scheduled = state["check"]
        self._watch_at = state["watch"]
        self._told = {k: set(v) for k, v in state["told"].items()}
        self.touched = set(state["touched"])
        self._noticed_links = dict(state["noticed_links"])

    def stale(self) -> list[tuple[FormationAgent, FormationAgent]]:
        """Agents relying on a failed (past its deadline) or dissolved agent, with it."""
        return self._stale()

    def is_gone(self, agent: FormationAgent) -> bool:
        """The agent failed or left: it is no part of the formation any more."""
        return agent.unique_id in self.gone

    def request(
        self,
        kind: str,
        who: Selector | FormationAgent,
        after_assembly: bool = False,
        at_rest: bool = False,
    ) -> None:
        """A failure or leave: at once, or (``at_rest``) at the next rest."""
        self.requests.append(Request(kind, who, after_assembly, at_rest))
        self.model.running = True
        self.poll()

    def leave_now(self, agent: FormationAgent) -> bool:
        """Graceful leave of this member at once (a spatial timeout); False if a heal is open."""
        if self._open or len(self.model.members) < 2:
            return False
        self._strike("leave", agent, trusted=True)
        return True

    def rejoin(self, agent: FormationAgent) -> None:
        """An agent that left meets the formation again: it is a newcomer like any other."""
        self.gone.pop(agent.unique_id, None)
        for other in self.model.agents:  # (its old neighbours took it for gone)
            other.dead.discard(agent.unique_id)

    # --- when a departure may happen ----------------------------------------------------
    def _settled(self) -> bool:
        model = self.model
        return (
            not self._open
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
        """Close the open heals if the formation is at rest; then start the next departure."""
        if not self._open and not self.requests:
            return  # the common case, after every delivery batch: nothing to do
        model = self.model
        if self.touched:
            touched, self.touched = self.touched, set()
            if self._watch_at == math.inf and self._stale(touched):
                self._watch()  # a member came to rely on a lost one (in what it just received)
        # A heal closes on the protocol's state: messages, notices and its own timed moves.
        # Searchers and detours move below the protocol and never hold it open (section 10).
        # (nor while a beacon instant is due: an agent relies on a lost one and will notice)
        if (
            self._open
            and not self._notices
            and not self.pool
            and self._watch_at == math.inf
            and model.network.idle
        ):
            if model.rest.moving():
                self._schedule_check(model.rest.motion_end)
                return
            # (searchers in spatial mode are free agents below the protocol: not waited for)
            waiting = model.members if model.spatial is not None else model.stalled_agents()
            if not any(a.waiting for a in waiting):
                self._close()
        while self.requests:
            head = self.requests[0]
            if head.at_rest:
                if not self._settled():
                    moving_until = self._moving_until()
                    if model.time < moving_until:
                        self._schedule_check(moving_until)
                    return
                if head.after_assembly and not model.timeline.assembled():
                    return
            agent = self._target(head.who)
            if agent is None:
                return  # no member to spare yet: it waits for one
            self.requests.popleft()
            self._strike(head.kind, agent)
            if head.at_rest:
                return

    def _target(self, who: Selector | FormationAgent) -> FormationAgent | None:
        """The agent a request strikes now, or None while none may be struck."""
        model = self.model
        if not isinstance(who, Selector):
            return None if self.is_gone(who) else who
        if who.name == "newcomer":
            for agent in reversed(list(model.agents)):
                free = agent.SF is Status.FREE and not agent.idle and not self.is_gone(agent)
                if free and agent.meeting is not None:
                    return agent
            who = Selector("random")
        if len(model.members) < 2:
            return None
        agent = model.resolve(who)
        return agent if agent in model.members else None  # (no leader mid-reassembly: wait)

    def _schedule_check(self, at: float) -> None:
        if at < self._check_scheduled or self._check_scheduled <= self.model.time:
            self._check_scheduled = at
            self.model.schedule_event(self._checked, at=at)

    def _checked(self) -> None:
        self._check_scheduled = math.inf
        self.poll()

    # --- a departure ---------------------------------------------------------------------
    def _strike(self, kind: str, agent: FormationAgent, trusted: bool = False) -> None:
        """The fault strikes now (``trusted``: a spatial timeout's leave, healed locally)."""
        model = self.model
        now = model.time
        k = len(self.heals)
        self.counts[kind] += 1
        member = agent in model.members
        record: dict[str, Any] = {
            "kind": kind,
            "time": now,
            "agent": agent.unique_id,
            "role": str(agent.public_role),
            "size_before": len(model.members),
            "during": self._during(),
            "heal_time": None,
            "messages": 0,
            "valid": None,
            "repair": "heal",
        }
        self.heals.append(record)
        self._open.append(record)
        self.gone[agent.unique_id] = now
        if agent in self.pool:
            self.pool.remove(agent)
        cause = ("heal", k)
        if member:
            model.members.remove(agent)
        else:
            self.free_failures += 1
        if kind == "leave" and member:
            clean = trusted or (agent.steady and agent.awaits is None and self._links_clean(agent))
            self._told[agent.unique_id] = {
                n.unique_id for n in (agent.left_n, agent.right_n) if n is not None
            }
            agent.sync_position()  # it stays where it is, a free agent again
            agent.offset, agent.world_pos = None, agent.position.copy()
            model.controller.deliver(
                Message(Signal.DEPART, None, agent, cause, Payload(clean=clean))
            )
        else:  # a failure (a newcomer that leaves just walks away: it has nobody to tell)
            steady = member and agent.steady and agent.awaits is None and not agent.lost_to
            self.last_beacon[agent.unique_id] = Payload(
                ln=agent.left_n, rn=agent.right_n, clean=steady
            )
            self._schedule_silence(agent, cause)
            agent.SF = Status.FREE  # inert: it neither leads nor answers any more
            agent.left_n = agent.right_n = None
        model.timeline.last_run = max(model.timeline.last_run, now)
        self._watch()  # agents waiting on it notice at the next beacon instant
        self.poll()

    def _during(self) -> str:
        """What the fault strikes in the middle of: "rest", or the kinds of work under way."""
        model = self.model
        kinds = {msg.cause[0] for msg, _ in model.network.in_flight()}
        if any(a.SF is Status.FREE and not a.idle and a.meeting is not None for a in model.agents):
            kinds.add("join")
        if any(a.held or a.switching for a in model.members):
            kinds.add("switch")
        kinds &= {"join", "balance", "switch", "heal"}
        return "+".join(sorted(kinds)) or "rest"

    def _in_flight(self, sender: FormationAgent, receiver: FormationAgent) -> bool:
        """Mail from the one to the other is still on its way."""
        return any(
            m.sender is sender and m.receiver is receiver for m, _ in self.model.network.in_flight()
        )

    def _link_clean(self, gone: FormationAgent, agent: FormationAgent) -> bool:
        """Nothing in flight between them and nothing lost: their beacons' counts agree."""
        if agent.unique_id in gone.lost_to or gone.unique_id in agent.lost_to:
            return False
        return not self._in_flight(gone, agent) and not self._in_flight(agent, gone)

    def check_link(self, gone: FormationAgent, agent: FormationAgent) -> None:
        """A Leave reaches a neighbour: mail it still has on the way to the leaver is lost."""
        if self._in_flight(agent, gone):
            agent.lost_to.add(gone.unique_id)

    def _leave_due(self, leaver: FormationAgent, agent: FormationAgent) -> bool:
        """The leaver's Leave to this neighbour is still in flight (a baseline's leave heals
        its own way: its neighbours are always left to it)."""
        return self.model.protocol != "thesis" or self._in_flight(leaver, agent)

    def _links_clean(self, agent: FormationAgent) -> bool:
        return all(
            self._link_clean(agent, n) for n in (agent.left_n, agent.right_n) if n is not None
        )

    def _schedule_silence(self, agent: FormationAgent, cause: tuple[str, int]) -> None:
        """Its listeners notice at the first beacon deadline missed after the failure."""
        period = self.beacon_period
        last_beacon = last_instant(self.model.time, period)
        deadline = last_beacon + self.beacon_timeout
        self._notices.append((deadline, agent, cause))
        self.model.schedule_event(self._notice_due, at=deadline)

    def _notice_due(self) -> None:
        """The beacon deadline has passed: the listeners take the silent member for failed."""
        now = self.model.time
        due = [(gone, cause) for t, gone, cause in self._notices if t <= now]
        self._notices = [n for n in self._notices if n[0] > now]
        for gone, cause in due:
            heard = self.last_beacon[gone.unique_id]
            listeners = [n for n in (heard.ln, heard.rn) if n is not None]
            listeners += [a for a, _ in self._stale() if a not in listeners and _refers(a, gone)]
            for listener in listeners:
                if self.is_gone(listener) or listener.idle:
                    continue
                self._notify(listener, gone, cause)
        self._watch()
        self.poll()

    def _notify(self, listener: FormationAgent, gone: FormationAgent, cause: tuple) -> None:
        """Hand a listener the Silence input of a gone (or dissolved) agent, with its beacon."""
        heard = self.last_beacon.get(gone.unique_id)
        if heard is None or gone.idle:
            payload = Payload(clean=False)
        else:
            payload = heard.copy()
            payload.clean = heard.clean and self._link_clean(gone, listener)
        listener.dead.add(gone.unique_id)
        self._noticed_links[listener.unique_id, gone.unique_id] = (
            listener.left_n is gone,
            listener.right_n is gone,
        )
        self.model.controller.deliver(Message(Signal.SILENCE, gone, listener, cause, payload))

    # --- the watch: beacons that name a gone or dissolved agent ------------------------------
    def _stale(
        self, among: Iterable[FormationAgent] | None = None
    ) -> list[tuple[FormationAgent, FormationAgent]]:
        """Agents (all, or these) that rely on one that has failed (past its deadline) or
        dissolved."""
        found = []
        noticed = {g.unique_id for _, g, _ in self._notices}
        for agent in self.model.agents if among is None else among:
            if agent.idle or agent.unique_id in self.gone:
                continue
            for other in _relied_on(agent):
                uid = other.unique_id
                known = uid in agent.dead
                if uid in noticed or (
                    known and other is not agent.awaits and not self._bridged_to(agent, other)
                ):
                    continue  # (taken for gone already; but what it awaits from it never comes,
                    # and a neighbour it has linked to since, bridging past another gone one,
                    # is silent too: it must notice again)
                if agent.unique_id in self._told.get(uid, ()) and self._leave_due(other, agent):
                    continue  # its Leave, still on its way, tells this neighbour
                if other.idle or uid in self.gone:
                    found.append((agent, other))
                    break
        return found

    def _bridged_to(self, agent: FormationAgent, other: FormationAgent) -> bool:
        """The agent, awaiting nothing, links to this gone one on a side it did not when it
        noticed it: it relinked since (a bridge past a second gone member) and will miss its
        beacons. (A protocol that keeps the link until its repair arrives is not re-told.)"""
        if agent.awaits is not None:
            return False
        left, right = self._noticed_links.get((agent.unique_id, other.unique_id), (False, False))
        return (other is agent.left_n and not left) or (other is agent.right_n and not right)

    def _watch(self) -> None:
        """Schedule the next beacon instant if an agent relies on a lost one or must rejoin."""
        if math.inf > self._watch_at > self.model.time:
            return  # the next beacon instant is due anyway: it looks at every agent
        if self.pool or self._stale():
            period = self.beacon_period
            at = next_instant(self.model.time, period)
            if at < self._watch_at or self._watch_at <= self.model.time:
                self._watch_at = at
                self.model.schedule_event(self._watch_due, at=at)

    def _watch_due(self) -> None:
        """A beacon instant: notices for silent or dissolved agents relied on; rejoins."""
        self._watch_at = math.inf
        for agent, other in self._stale():
            if not agent.idle and not self.is_gone(agent):
                cause = self._open[-1] if self._open else None
                k = self.heals.index(cause) if cause is not None else len(self.heals) - 1
                self._notify(agent, other, ("heal", k))
        self._rejoin()
        self._watch()
        self.poll()

    def _dissolved(self, agent: FormationAgent, member: bool) -> None:
        """An agent has left its piece (x36-x41): clear its state; it will meet the formation."""
        if agent.idle:
            return
        agent.sync_position()
        agent.offset, agent.world_pos = None, agent.position.copy()
        agent.SF = Status.FREE
        agent.R, agent.A, agent.RN, agent.B = (
            Role.LEADER,
            Alignment.RIGHT,
            NeighbourRole.LEADER,
            Balance.BALANCED,
        )
        agent.left_n = agent.right_n = agent.busy_with = agent.awaits = agent.meeting = None
        agent.link_from = None
        agent.left_count = agent.right_count = 0
        agent.held = agent.switching = False
        agent.awaiting.clear()
        agent.orders.clear()
        agent.switch_target = None
        agent.deferred = []
        agent.pending_side = None
        agent.pending_sends = []
        agent.census = {}
        agent.lost_to = set()
        agent.dead = set()  # it rejoins only once no mail is in flight: nothing stale is left
        for record in self._open:
            record["repair"] = "reassembly"
        if self.is_gone(agent):
            return  # a member leaving mid-operation: it dissolved its piece as it went
        if member:
            self.dissolved += 1
        agent.idle = True
        self.pool.append(agent)
        self._watch()

    def _rejoin(self) -> None:
        """The dissolved agents meet the formation again; with none left, the first founds it."""
        model = self.model
        if not self.pool or not model.network.idle:
            return
        kept = {id(m.sender) for a in model.agents if not self.is_gone(a) for m in a.deferred}
        if any(id(agent) in kept for agent in self.pool):
            return  # a member still keeps its old request: it must drop it first (x37)
        relied = {
            id(o) for a in model.agents if not a.idle and not self.is_gone(a) for o in _relied_on(a)
        }
        if any(id(agent) in relied for agent in self.pool):
            return  # a newcomer still waits on one of them: it must notice first (x36)
        if not model.members:
            seed = self.pool.pop(0)
            seed.idle = False
            seed.SF = Status.IN_FORMATION
            seed.R = Role.LEADER
            seed.F = model.timeline.ordered_formation  # every order so far, taken at once
            model.timeline.orders.clear()
            # every order given so far that no switch wave started is carried out by this
            # founding: the formation stands in the last ordered shape at once
            waves = model.ledger.switches
            self.orders_by_reseed = max(self.orders_by_reseed, model.timeline.orders_given - waves)
            seed.offset = list(model.frame.offset_of_world(seed.world_pos))
            model.ledger.found(seed)
            self.reseeds += 1
        pool, self.pool = self.pool, []
        for agent in pool:
            agent.idle = False
            member = model.resolve(Selector("random"))
            model.discover(agent, member)
            self.rejoins.add(agent.join_index)

    def _close(self) -> None:
        """The formation is at rest again: record the heals' time, cost and validity."""
        model = self.model
        records, self._open = self._open, []
        last = max(record["time"] for record in records)
        end = max(model.network.last_delivery, model.rest.motion_end, last)
        end = max([end] + [self._last_notice(r) for r in records])
        snap = model.snapshot()
        snap["at_rest"] = True  # quiescent now but for later scripted events
        if model.spatial is not None:  # detours and searches go on below the protocol
            snap = model.spatial.settled_view(snap)
        valid = not invariants.violations(snap)
        for record in records:
            k = self.heals.index(record)
            record["heal_time"] = end - record["time"]
            record["messages"] = model.network.cause_counts.get(("heal", k), 0)
            record["valid"] = valid
        model.timeline.last_run = max(model.timeline.last_run, end)
        model.run_script()

    def _last_notice(self, record: dict[str, Any]) -> float:
        if record["kind"] == "leave" and record["role"] != "free":
            return record["time"]
        period = self.beacon_period
        return last_instant(record["time"], period) + self.beacon_timeout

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
            total += max(
                0, instants_at_or_before(end, period) - instants_at_or_before(start, period)
            )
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
            "free_failures": self.free_failures,
            "dissolved": self.dissolved,
            "reseeds": self.reseeds,
            "switch_orders": model.timeline.orders_given,
            "switch_orders_by_reseed": self.orders_by_reseed,
            "rejoin_messages": sum(
                model.network.cause_counts.get(("join", k), 0) for k in self.rejoins
            ),
        }

    def pieces(self) -> list[list[int]]:
        """The members' chains: the ids linked to each other, piece by piece."""
        members = self.model.members
        inside = {id(m) for m in members}
        seen: set[int] = set()
        found = []
        for start in members:
            if id(start) in seen:
                continue
            piece, stack = [], [start]
            while stack:
                agent = stack.pop()
                if id(agent) in seen:
                    continue
                seen.add(id(agent))
                piece.append(agent.unique_id)
                stack += [
                    n for n in (agent.left_n, agent.right_n) if n is not None and id(n) in inside
                ]
            found.append(sorted(piece))
        return found

    def partition(self, at_rest: bool) -> dict[str, Any] | None:
        """Which pieces the members fell into at rest and why, when they are not one chain
        (a splice splits the chain for a moment: only rest is judged)."""
        if not at_rest:
            return None
        pieces = self.pieces()
        if len(pieces) < 2:
            return None
        leaders = [a.unique_id for a in self.model.members if a.is_leader]
        return {
            "pieces": pieces,
            "why": (
                f"{len(pieces)} chains with no link between them (leaders {leaders}): no heal "
                "row relinked them and none dissolved (docs/protocol.md section 11)"
            ),
        }


def _relied_on(agent: FormationAgent) -> tuple[FormationAgent, ...]:
    """The agents whose beacons this one listens to: neighbours, the awaited, the one met."""
    others = [agent.left_n, agent.right_n, agent.busy_with, agent.awaits]
    if agent.pending_side is not None:
        others.append(agent.link_from)
    if agent.SF is Status.FREE:
        others.append(agent.meeting)
    return tuple(o for o in others if o is not None)


def _refers(agent: FormationAgent, other: FormationAgent) -> bool:
    return any(o is other for o in _relied_on(agent))
