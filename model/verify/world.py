"""One explored system: a real model whose deliveries are chosen, saved and restored per state."""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cache
from itertools import product
from operator import attrgetter
from typing import Any

import numpy as np

from model.engine.network import Network
from model.model import FormationModel
from model.protocol.agents import FormationAgent
from model.protocol.messages import Message
from model.protocol.state import (
    NOT_MESSAGES,
    Formation,
    Status,
)
from model.verify import fingerprint
from model.verify.case import Case
from model.verify.fingerprint import encode

#: Agent fields that are not protocol state: motion, and the accounting that never feeds back.
NOT_STATE = frozenset(
    {"model", "unique_id", "world_pos", "heading", "detour", "motion_from", "motion_start"}
    | {"motion_end", "join_index", "met", "arrival_time", "last_counted_join", "switch_cause"}
)
#: Model fields saved and restored with each state (the leader and the join account).
LEDGER_FIELDS = (
    "members",
    "leader",
    "joins",
    "balance_maneuvers",
    "leader_reassignments",
    "joins_left",
    "joins_right",
    "switch_orders",
    "switches",
    "arrivals",
)
#: Timeline fields saved and restored with each state (the orders are changed in place: the
#: model's rest reads that very list).
TIMELINE_FIELDS = ("ordered_formation",)
BASE_INTERVAL = 20.0  # the base formation's joins, one at a time, well apart

#: A transition: ("deliver", sender id, receiver id), ("event", group, chosen member ids),
#: ("fault", "fail" or "leave", agent id) or ("timer", chosen member ids): the next timed
#: event the model scheduled (a beacon deadline or instant), with the members its rejoins meet.
Transition = tuple
#: Agent fields holding sets of agent ids (encoded as canonical labels).
ID_SETS = ("lost_to", "dead")


class FifoNetwork(Network):
    """Per-link FIFO channels holding every message in flight; the explorer delivers them."""

    def __init__(self, model: FormationModel) -> None:
        super().__init__(model, lambda: 0.0, lambda m: None, lambda: None)
        self.model = model
        self.links: dict[tuple[int, int], tuple[Message, ...]] = {}

    @property
    def idle(self) -> bool:
        """True when no message is in flight."""
        return not self.links

    def in_flight(self) -> list[tuple[Message, float]]:
        """Every message in flight (no delivery time: deliveries are untimed)."""
        return [(m, 0.0) for queue in self.links.values() for m in queue]

    def send(self, message: Message) -> None:
        """Append the message to its link's channel and count it (as ``Network.send``: mail
        sent to an agent its sender took for failed is known lost at once)."""
        message.sent_at = self.model.time
        who = message.sender
        if who is not None and who.dead and message.receiver.unique_id in who.dead:
            who.lost_to.add(message.receiver.unique_id)
        sender = -1 if message.sender is None else message.sender.unique_id
        key = (sender, message.receiver.unique_id)
        self.links[key] = (*self.links.get(key, ()), message)
        if message.signal not in NOT_MESSAGES:
            self.total += 1
            self.signal_counts[str(message.signal)] += 1
            self.cause_counts[message.cause] += 1
            self.receiver_counts[message.receiver.unique_id] += 1

    def pop(self, link: tuple[int, int]) -> Message:
        """Take the oldest message of a link."""
        queue = self.links[link]
        if len(queue) == 1:
            del self.links[link]
        else:
            self.links[link] = queue[1:]
        return queue[0]


def _counter(items: tuple) -> Counter:
    """A Counter of these items, built at C speed (``Counter()`` runs Python code)."""
    out: Counter = Counter.__new__(Counter)
    dict.update(out, items)
    return out


#: How a container kept frozen in a saved state (a tuple: of its items, for a mapping) is
#: made again on restore, by the container's type.
THAW: dict[type, Callable[[tuple], Any]] = {
    list: list,
    deque: deque,
    set: set,
    dict: dict,
    Counter: _counter,
}


def _same(a: Any, b: Any) -> bool:
    """Strictly the same value: the very object, or of one type and equal (a float of one
    sign too; a tuple item by item); any other object only itself."""
    if a is b:
        return True
    kind = type(a)
    if kind is not type(b):
        return False
    if kind is tuple:
        return len(a) == len(b) and all(map(_same, a, b))
    if kind is float:
        return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    return kind in (int, str) and a == b


def _shared(new: tuple, old: tuple) -> tuple:
    """The old saved agent if the new one is strictly the same, field by field, else the new."""
    return old if all(map(_same, new, old)) else new


def _frozen(value: Any) -> tuple:
    """A container as the tuple its type's ``THAW`` makes it again from."""
    return tuple(value.items()) if isinstance(value, dict) else tuple(value)


@dataclass(frozen=True, slots=True)
class Saved:
    """Everything a state restores: the agents (their fields in ``World.keys`` order, each
    container frozen to a tuple), the model's account, the channels. Accounting that never
    feeds back (message and firing tallies) is not saved: it runs on along the search."""

    agents: tuple[tuple, ...]
    model: tuple
    ledger: tuple
    links: tuple[tuple[tuple[int, int], tuple[Message, ...]], ...]
    next_group: int
    faults: dict[str, Any] | None = None  # the failures' account, the timers, the clock


class Chooser:
    """Stands in for the model's rng: each ``integers(n)`` (a random member) is a given choice.

    ``choices`` are member ids, used in turn (the first member once they run out); ``asked``
    notes the members offered at each draw, so that a trial run lists every choice.
    """

    def __init__(self, model: FormationModel) -> None:
        self.model = model
        self.choices: tuple[int, ...] = ()
        self.asked: list[tuple[int, ...]] = []

    def integers(self, n: int) -> int:
        """The index, among the members, of the next chosen member."""
        ids = tuple(a.unique_id for a in self.model.members)
        k = len(self.asked)
        self.asked.append(ids)
        if k < len(self.choices) and self.choices[k] in ids:
            return ids.index(self.choices[k])
        return 0

    def uniform(self, low: float, high: float) -> float:
        """A spawn angle (unused: the explorer's newcomers discover their member directly)."""
        return low


def base_model(case: Case) -> FormationModel:
    """The case's formation of ``base`` members at rest, assembled by joins at the leader."""
    events = [{"t": BASE_INTERVAL * k, "arrive": "leader"} for k in range(1, case.base)]
    model = FormationModel(formation=str(case.formation), events=events, rng=0)
    model.run_to_rest()
    return model


@cache
def member_names(shape: Formation, base: int) -> tuple[str, ...]:
    """The members of the base formation by slot: leader, L1.., R1.. (what arrivals meet)."""
    model = base_model(Case(shape, base))
    names = ["leader"]
    for side, letter in (("left", "L"), ("right", "R")):
        current, k = model.leader_agent.neighbour(side), 0
        while current is not None and k < len(model.members):
            k += 1
            names.append(f"{letter}{k}")
            current = current.neighbour(side)
    return tuple(names)


class World:
    """A model, its newcomers and its channels; transitions are applied to it in place."""

    def __init__(self, case: Case) -> None:
        self.case = case
        self.groups = case.groups
        self.model = model = base_model(case)
        origin = np.zeros(2)
        # The newcomers exist from the start, free: an arrival is their discovery of a member.
        self.newcomers: list[list[FormationAgent]] = [
            [model.engine.agent_class(model, origin) for e in group if e.arrive is not None]
            for group in self.groups
        ]
        self.network = FifoNetwork(model)
        model.network = self.network
        model.controller.send = self.network.send  # the controller's one way out
        self.agents: tuple[FormationAgent, ...] = tuple(sorted(model.agents, key=_uid))
        self.by_id = {a.unique_id: a for a in self.agents}
        self.fields = tuple(k for k in vars(self.agents[0]) if k not in NOT_STATE)
        # Saving: every field of an agent, by these keys; the containers by their place.
        self.keys = tuple(vars(self.agents[0]))
        self._agent_of = attrgetter(*self.keys)
        kinds: dict[int, type] = {}
        for a in self.agents:
            if tuple(vars(a)) != self.keys:
                raise ValueError(f"agent {a.unique_id}: other fields than agent 0's")
            for k, v in enumerate(vars(a).values()):
                if type(v) in THAW and kinds.setdefault(k, type(v)) is not type(v):
                    raise ValueError(f"agent field {self.keys[k]}: more than one container type")
        self.containers = tuple(sorted(kinds.items()))
        self.thaw = tuple((self.keys[k], THAW[kind]) for k, kind in self.containers)
        self._ledger_of = attrgetter(*LEDGER_FIELDS)
        self._encode_agent = fingerprint.AgentEncoder(self.fields)
        self._subst = fingerprint.substitution(self.agents)
        self.next_group = 0
        # Faults (issue 17): the model's timed events are kept here, run as transitions.
        self.faults_used = 0
        self.timers: list[tuple[float, int, Callable[[], None]]] = []
        self._timer_ids = 0
        self.chooser = Chooser(model)
        if case.faults:
            model.schedule_event = self._schedule  # type: ignore[method-assign]
            model.rng = self.chooser

    def _schedule(self, function: Callable[[], None], *, at: float, **_: Any) -> None:
        """The model's schedule_event: the event waits here for its transition."""
        self._timer_ids += 1
        self.timers.append((float(at), self._timer_ids, function))
        self.timers.sort(key=lambda e: e[:2])

    # --- saving and restoring ------------------------------------------------------------
    def save(self, like: Saved | None = None) -> Saved:
        """The current state, to restore later (sharing the agents that are as in ``like``,
        a state saved before: one transition changes few agents)."""
        model, net = self.model, self.network
        ledger = zip(LEDGER_FIELDS, self._ledger_of(model.ledger), strict=True)
        agents = tuple(self._save_agent(a) for a in self.agents)
        if like is not None:
            agents = tuple(map(_shared, agents, like.agents))
        return Saved(
            agents=agents,
            model=(
                tuple(model.timeline.orders),
                *(getattr(model.timeline, k) for k in TIMELINE_FIELDS),
            ),
            ledger=tuple(_ledger_frozen(k, v) for k, v in ledger),
            links=tuple(net.links.items()),
            next_group=self.next_group,
            faults=self._save_faults() if self.case.faults else None,
        )

    def _save_agent(self, agent: FormationAgent) -> tuple:
        values = list(self._agent_of(agent))
        for k, kind in self.containers:
            v = values[k]
            if v is not None:
                if type(v) is not kind:
                    raise TypeError(f"agent field {self.keys[k]}: {type(v).__name__}, not {kind}")
                values[k] = _frozen(v) if v else ()
        return tuple(values)

    def _save_faults(self) -> dict[str, Any]:
        f = self.model.failures
        heals = [dict(h) for h in f.heals]
        return {
            "used": self.faults_used,
            "timers": list(self.timers),
            "time": self.model.time,
            "running": self.model.running,
            "last_run": self.model.timeline.last_run,
            "requests": list(f.requests),
            "gone": dict(f.gone),
            "last_beacon": dict(f.last_beacon),
            "heals": heals,
            "counts": dict(f.counts),
            "numbers": (f.free_failures, f.dissolved, f.reseeds),
            "rejoins": set(f.rejoins),
            "pool": list(f.pool),
            "schedule": f.schedule_state(),
        }

    def _restore_faults(self, saved: dict[str, Any]) -> None:
        f, model = self.model.failures, self.model
        self.faults_used = saved["used"]
        self.timers = list(saved["timers"])
        model.time = saved["time"]
        model.running = saved["running"]
        model.timeline.last_run = saved["last_run"]
        f.requests = deque(saved["requests"])
        f.gone = dict(saved["gone"])
        f.last_beacon = dict(saved["last_beacon"])
        f.heals = [dict(h) for h in saved["heals"]]
        f.counts = dict(saved["counts"])
        f.free_failures, f.dissolved, f.reseeds = saved["numbers"]
        f.rejoins = set(saved["rejoins"])
        f.pool = list(saved["pool"])
        f.restore_schedule_state(saved["schedule"])

    def restore(self, saved: Saved) -> None:
        """Go back to a saved state (it can be restored again)."""
        keys, containers = self.keys, self.thaw
        for agent, values in zip(self.agents, saved.agents, strict=True):
            fields = vars(agent)
            fields.update(zip(keys, values, strict=True))
            for k, thaw in containers:
                v = fields[k]
                if v is not None:
                    fields[k] = thaw(v)
        model, net = self.model, self.network
        model.timeline.orders[:] = saved.model[0]
        for k, v in zip(TIMELINE_FIELDS, saved.model[1:], strict=True):
            setattr(model.timeline, k, v)
        for k, v in zip(LEDGER_FIELDS, saved.ledger, strict=True):
            setattr(model.ledger, k, _ledger_thawed(k, v))
        net.links = dict(saved.links)
        self.next_group = saved.next_group
        if saved.faults is not None:
            self._restore_faults(saved.faults)

    # --- transitions ----------------------------------------------------------------------
    def enabled(self) -> list[Transition]:
        """Every transition enabled now: each link's oldest message, the next event group, the
        next timed event and the faults that may strike."""
        out: list[Transition] = [("deliver", s, r) for s, r in sorted(self.network.links)]
        return self.event_transitions() + self.timer_transitions() + out + self.fault_transitions()

    def quiescent(self) -> bool:
        """Nothing left to deliver, happen or time out (only faults could still strike)."""
        return not self.network.links and not self.timers and self.next_group >= len(self.groups)

    def fault_transitions(self) -> list[Transition]:
        """A failure of each agent that may be struck now, and a leave of each such member.

        As ``model.failures`` picks its targets: a member while at least two are members, or
        a newcomer still negotiating with the member it met (its leave is a walk away, the
        same as its failure: only the failure is listed).
        """
        if self.faults_used >= self.case.faults:
            return []
        model, failures = self.model, self.model.failures
        out: list[Transition] = []
        members = model.members
        if len(members) >= 2:
            for agent in sorted(members, key=_uid):
                if not failures.is_gone(agent):
                    out += [("fault", "fail", agent.unique_id), ("fault", "leave", agent.unique_id)]
        for agent in self.agents:
            free = agent.SF is Status.FREE and not agent.idle and not failures.is_gone(agent)
            if free and agent.meeting is not None and agent not in members:
                out.append(("fault", "fail", agent.unique_id))
        return out

    def timer_transitions(self) -> list[Transition]:
        """The next timed event, once per choice of the members its rejoins meet."""
        if not self.timers:
            return []
        bound = self.case.latency
        if bound is not None:  # mail sent more than the bound before the event is in by then
            at = self.timers[0][0]
            if any(m.sent_at + bound < at for q in self.network.links.values() for m in q):
                return []
        failures = self.model.failures
        if self.timers[0][2].__name__ != "_watch_due" or not (failures.pool or failures.stale()):
            return [("timer", ())]  # (only a beacon instant's rejoins draw members)
        saved = self.save()
        self.chooser.asked = []
        self._fire(())
        asked = self.chooser.asked
        self.restore(saved)
        self.chooser.asked = []
        return [("timer", choice) for choice in product(*asked)]

    def _fire(self, choice: tuple[int, ...]) -> str:
        """Run the next timed event at its time, the rejoins meeting the chosen members."""
        at, _, function = self.timers.pop(0)
        if at > self.model.time:
            self.model.time = at
        self.chooser.choices = choice
        self.chooser.asked = []
        try:
            function()
        finally:
            self.chooser.choices = ()
        return f"t={at:g} {function.__name__.strip('_')}"

    def event_transitions(self) -> list[Transition]:
        """The next group of scripted events, once per choice of the members ``random`` meets."""
        if self.next_group >= len(self.groups):
            return []
        group = self.groups[self.next_group]
        randoms = sum(1 for e in group if e.arrive is not None and e.arrive.name == "random")
        ids = sorted(a.unique_id for a in self.model.members)
        return [("event", self.next_group, choice) for choice in product(ids, repeat=randoms)]

    def apply(self, transition: Transition) -> list[str]:
        """Take a transition; what happened, for a trace (ProtocolError on a gap)."""
        model = self.model
        if transition[0] == "deliver":
            _, s, r = transition
            msg = self.network.pop((s, r))
            model.deliver_message(msg)  # (mail to a gone agent is lost there, section 11)
            model.after_batch()
            return [f"deliver {msg.signal} {s}->{r}"]
        if transition[0] == "timer":
            if not self.timers:
                raise ValueError("no timed event is due")
            return [self._fire(tuple(transition[1]))]
        if transition[0] == "fault":
            _, kind, uid = transition
            if transition not in self.fault_transitions():
                raise ValueError(f"{kind} of agent {uid} cannot strike here")
            self.faults_used += 1
            model.failures.request(kind, self.by_id[uid])  # strikes at once (model.failures)
            model.after_call()
            return [f"{kind} {uid} at t={model.time:g}"]
        _, g, choice = transition
        if g != self.next_group:
            raise ValueError(f"event group {g} is not next (next is {self.next_group})")
        self.next_group += 1
        done, picks, newcomers = [], iter(choice), iter(self.newcomers[g])
        for event in self.groups[g]:
            if event.arrive is not None:
                if event.arrive.name == "random":
                    member = self.by_id[next(picks)]
                else:
                    member = model.resolve(event.arrive)
                agent = next(newcomers)
                model.discover(agent, member)
                done.append(f"arrive {agent.unique_id} meets {member.unique_id}")
            else:
                model.order_switch(str(event.switch))
                done.append(f"switch order {event.switch}")
        return done

    # --- reading the state ---------------------------------------------------------------
    def link_loads(self) -> Iterator[int]:
        """The number of messages in flight on each busy link."""
        return (len(q) for q in self.network.links.values())

    def key(self) -> bytes:
        """A canonical hash of the protocol state, the same for states equal up to agent names."""
        return self.labelled_key()[0]

    def labelled_key(self) -> tuple[bytes, dict[int, int]]:
        """The canonical hash and the labelling (agent id -> canonical label) it was taken in.

        Two states with the same hash are the same up to the renaming that maps one's labels
        onto the other's: a transition named by labels means the same in both
        (``model.verify.fingerprint``: the encoding, the hash and its omission probability).
        """
        order = self._canonical_order()
        label = {a.unique_id: i for i, a in enumerate(order)}
        subst = self._subst
        fingerprint.relabel(subst, order)
        encode_agent = self._encode_agent
        agents = tuple(encode_agent(a, subst, label) for a in order)
        message = fingerprint.message
        links = tuple(
            sorted(
                (label[s] if s >= 0 else -1, label[r], tuple(message(m, subst) for m in q))
                for (s, r), q in self.network.links.items()
            )
        )
        leader = label[self.model.leader_agent.unique_id]
        model = (leader, encode(self.model.timeline.orders, label))
        faults = self._encode_faults(label) if self.case.faults else ()
        return fingerprint.digest((agents, links, model, self.next_group, faults)), label

    def _encode_faults(self, label: dict[int, int]) -> tuple:
        """The failures' protocol state in labels, its times relative to now."""
        f, now = self.model.failures, self.model.time

        def rel(t: float) -> float:
            return t - now if math.isfinite(t) else t

        gone = sorted(label[u] for u in f.gone)
        ages = ()
        if self.case.latency is not None:  # (when each message in flight was sent)
            ages = tuple(
                sorted(
                    (label[s] if s >= 0 else -1, label[r], tuple(m.sent_at - now for m in q))
                    for (s, r), q in self.network.links.items()
                )
            )
        beacons = sorted(
            (label[u], encode(p.ln, label), encode(p.rn, label), p.clean)
            for u, p in f.last_beacon.items()
        )
        return (
            self.faults_used,
            round(now % f.beacon_period, 9),
            tuple((rel(t), fn.__name__) for t, _, fn in self.timers),
            gone,
            beacons,
            tuple(label[a.unique_id] for a in f.pool),
            len(f.open_heals),
            len(f.requests),
            tuple((rel(t), label[a.unique_id]) for t, a, _ in f.notices_due),
            rel(f.timers[0]),
            rel(f.timers[1]),
            sorted((label[k], sorted(label[u] for u in v)) for k, v in f.told.items()),
            sorted((label[a], label[g], links) for (a, g), links in f.noticed_links.items()),
            ages,
        )

    @staticmethod
    def _local(agent: FormationAgent) -> bytes:
        """A cheap signature of the agent's own state (the first sort key; any choice is sound)."""
        offset = agent.offset
        codes = fingerprint.CODES
        return fingerprint.sort_key(
            (
                codes[agent.F],
                codes[agent.R],
                codes[agent.SF],
                codes[agent.A],
                codes[agent.RN],
                codes[agent.B],
                None if offset is None else tuple(offset),
                agent.held,
                agent.switching,
                agent.pending_side,
                len(agent.deferred),
                agent.busy_with is None,
                agent.left_n is None,
                agent.right_n is None,
            )
        )

    def _canonical_order(self) -> list[FormationAgent]:
        """Agents sorted by their own state, then by their neighbours' and their mail's."""
        local = {a.unique_id: self._local(a) for a in self.agents}
        mail: dict[int, list[tuple]] = {a.unique_id: [] for a in self.agents}
        codes = fingerprint.CODES
        for (s, r), queue in self.network.links.items():
            if s >= 0:
                for m in queue:
                    mail[s].append((1, codes[m.signal], local[r]))
                    mail[r].append((0, codes[m.signal], local[s]))
        refined = {}
        for a in self.agents:
            nb = [local[n.unique_id] if n is not None else b"" for n in (a.left_n, a.right_n)]
            refined[a.unique_id] = (local[a.unique_id], nb, sorted(mail[a.unique_id]))
        return sorted(self.agents, key=lambda a: (refined[a.unique_id], a.unique_id))


def independent(t: Transition, u: Transition, faults: bool = False) -> bool:
    """Deliveries to different receivers commute and never disable each other; events do not.

    With ``faults`` every transition is taken as dependent on every other: a delivery may
    also touch its sender (mail to a gone agent is lost, and the sender notes it) and the
    watch the failures schedule (``model.failures._watch``); even deliveries whose agents
    are all different do not commute: two that each dissolve their receiver append them to
    the failures' one pool in their order, and the pool's order decides who founds the
    formation anew (line 3+[leader] with one fault: the reduced search found 10613 states,
    the plain one 10620).
    """
    return not faults and t[0] == "deliver" and u[0] == "deliver" and t[2] != u[2]


def relabel(t: Transition, mapping: dict[int, int]) -> Transition:
    """A transition with its agents renamed."""
    if t[0] == "deliver":
        return ("deliver", mapping.get(t[1], t[1]), mapping[t[2]])
    if t[0] == "fault":
        return ("fault", t[1], mapping[t[2]])
    if t[0] == "timer":
        return ("timer", tuple(mapping[m] for m in t[1]))
    return ("event", t[1], tuple(mapping[m] for m in t[2]))


def _uid(agent: FormationAgent) -> int:
    return agent.unique_id


def _index_of(items: list[Any], item: Any) -> int:
    """The position of this very object in the list."""
    return next(k for k, x in enumerate(items) if x is item)


def _ledger_frozen(name: str, value: Any) -> Any:
    """A ledger field as saved: containers frozen (the joins: each record's items too)."""
    if name == "joins":
        return tuple((k, _interned(tuple(v)), tuple(v.values())) for k, v in value.items())
    return _frozen(value) if type(value) in THAW else value


_KEYS: dict[tuple, tuple] = {}  # each join record's keys, one tuple shared by every state


def _interned(keys: tuple) -> tuple:
    """One shared tuple for these keys (a join record's keys are few and always the same)."""
    return _KEYS.setdefault(keys, keys)


def _ledger_thawed(name: str, value: Any) -> Any:
    """A ledger field made again from what ``_ledger_frozen`` saved."""
    if name == "joins":
        return {k: dict(zip(keys, values, strict=True)) for k, keys, values in value}
    return list(value) if name == "members" else value
