"""FormationModel: identical agents self-organise into a line, column or wedge (Mesa events)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from mesa import DataCollector, Model

from model.engine.clock import CLOCK_LIMIT, check_clock
from model.engine.engines import check_compiled_covers, check_engine
from model.engine.eventloop import EventLoop
from model.engine.mesa_compat import time_of
from model.engine.messages import MessageEngine
from model.engine.network import LATENCY_MODELS, Network, make_latency_sampler
from model.engine.reliable import ReliableLinks, check_loss
from model.engine.rest import Rest
from model.modes.failures import (
    Failures,
    Request,
    assembly_window,
    check_beacons,
    check_generated,
    check_losses,
)
from model.modes.script import (
    FAIL_AT,
    ScriptEvent,
    Selector,
    check_number,
    check_switch_sequence,
    generated_arrivals,
    parse_events,
    parse_formation,
    parse_selector,
    parse_switch,
)
from model.modes.spatial import Spatial, check_spatial, scale
from model.modes.timeline import Timeline
from model.params import (
    WITHOUT_EVENTS,
    annotations,
    check_value,
    docstring,
    resolve,
    signature,
)
from model.protocol.agents import FormationAgent
from model.protocol.baselines import check_protocol, make_controller
from model.protocol.controller import Controller, ProtocolError
from model.protocol.ledger import Ledger
from model.protocol.messages import Message
from model.protocol.state import Role, Signal, Status
from model.scenario import read_scenario
from model.world.frame import Frame
from model.world.geometry import check_scale, unit_heading
from model.world.shape import slot_errors
from model.world.space import FormationSpace

SNAPSHOT_SCHEMA = 1
SPATIAL_METRICS = {  # scripted runs report the spatial metrics too, at their empty values
    "avoidance_episodes": 0,
    "recovery_error_max": None,
    "lost_to_timeout": 0,
    "rejoin_time": None,
    "out_of_range": 0,
}
SPAWN_DISTANCE = 3.0  # a newcomer appears this many spacings from the member it meets


class FormationModel(Model):
    """The behaviour-level simulation of section 4.1 as a discrete-event Mesa model.

    Its keywords, their defaults and their checks are the table ``model.params.KEYWORDS``:
    the signature and the rest of this docstring are generated from it. Combinations that
    cannot run (``events`` with ``n_agents``, ``timed_moves`` without a velocity, the wave
    engine with loss ...) raise a one-line ValueError here.
    """

    #: Called with (agent, dx, dy) at every move of an agent in the frame, if set (issue 31:
    #: model.protocol.baselines.meter counts every method's slot changes the same way).
    motion_meter: Callable[[Any, float, float], None] | None = None

    def __init__(self, *args: Any, **keywords: Any) -> None:
        p = resolve(keywords, args)  # every keyword (model.params.KEYWORDS), defaults filled in
        arrival, loss = p.arrival, p.loss
        self.formation = parse_formation(p.formation)
        check_clock(check_number(p.latency, "latency", strict=True), "latency")
        check_scale(check_number(p.spacing, "spacing", strict=True), "spacing")
        check_clock(check_number(p.arrival_interval, "arrival_interval"), "arrival_interval")
        check_scale(check_number(p.formation_velocity, "formation_velocity"), "formation_velocity")
        if p.latency_model not in LATENCY_MODELS:
            raise ValueError(
                f"latency_model {p.latency_model!r}: expected one of {', '.join(LATENCY_MODELS)}"
            )
        if p.timed_moves and p.formation_velocity <= 0:
            raise ValueError(
                f"timed_moves=True with formation_velocity {p.formation_velocity!r}: "
                "timed moves need formation_velocity > 0"
            )
        self.heading = unit_heading(p.heading)
        if not isinstance(p.timed_moves, bool):
            raise ValueError(f"timed_moves {p.timed_moves!r}: expected true or false")
        if not isinstance(p.trace, bool):
            raise ValueError(f"trace {p.trace!r}: expected true or false")
        engine_class = check_engine(p.engine, p.latency_model, p.timed_moves, p.trace, p.mode)
        if p.rng is not None and (
            isinstance(p.rng, bool) or not isinstance(p.rng, int) or p.rng < 0
        ):
            raise ValueError(f"rng {p.rng!r}: expected a non-negative integer seed or None")
        beacon_period, beacon_timeout = check_beacons(p.beacon_period, p.beacon_timeout)
        spatial = check_spatial(
            p.mode,
            p.searching_velocity,
            beacon_period,
            p.beacon_range,
            p.workspace,
            p.contact_range,
            p.obstacles,
            p.recovery_timeout,
            p.formation_velocity,
            p.n_agents,
            p.lost,
            p.drift,
        )
        if p.mode == "spatial":
            for name, value in (("arrival", arrival), ("events", p.events)):
                if value is not None:
                    raise ValueError(
                        f"{name} given with mode 'spatial': free agents find the formation "
                        "themselves; give n_agents only"
                    )
            if p.sequential:
                raise ValueError("sequential=True with mode 'spatial': arrivals are not scripted")
            arrival = "leader"
        script = self._script_from(p.n_agents, arrival, p.arrival_interval, p.switches, p.events)
        n_free = sum(1 for e in script if e.arrive is not None)
        loss = check_loss(loss)
        check_generated(p.failures, p.leaves, p.fail_target)
        departures = [e for e in script if e.fail is not None or e.leave is not None]
        # protocol (issue 16): a baseline refuses in one line what it cannot do
        check_protocol(
            p.protocol, engine=p.engine, mode=p.mode, failures=p.failures, leaves=p.leaves,
            departures=len(departures), switches=any(e.switch is not None for e in script),
            loss=loss, latency_model=p.latency_model,
        )  # fmt: skip
        check_losses(len(departures) + p.failures + p.leaves, n_free)
        if p.engine == "waves" and (loss or p.failures or p.leaves or departures):
            raise ValueError(
                "engine 'waves' with message loss, failures or leaves: the wave engine "
                "applies loss-free joins only; use engine 'messages'"
            )
        # (section 10: a due balance before kept newcomers, by default in a spatial rush)
        balance_first = check_value("balance_first", p.balance_first)  # (the table's check)
        if balance_first is None:
            balance_first = p.mode == "spatial" and scale(p.n_agents) > 1.0
        if p.engine == "compiled":
            check_compiled_covers(
                p.protocol, loss, p.failures, p.leaves, len(departures), balance_first
            )
        if p.mode == "spatial":
            script = [e for e in script if e.arrive is None]
        if script and script[-1].t > CLOCK_LIMIT / 4:
            check_clock(script[-1].t, "the last scripted event's time", CLOCK_LIMIT / 4)
        check_switch_sequence(self.formation, script)
        if not isinstance(p.sequential, bool):
            raise ValueError(f"sequential {p.sequential!r}: expected true or false")
        if p.sequential and p.events is not None:
            raise ValueError("sequential=True with events: scenario events give their own times")
        waiting = [e.arrive for e in script if p.sequential and e.arrive is not None]
        if p.sequential:
            script = [e for e in script if e.arrive is None]

        if p.fail_at not in FAIL_AT:
            raise ValueError(f"fail_at {p.fail_at!r}: expected one of {', '.join(FAIL_AT)}")
        if p.fail_at == "assembly" and p.protocol != "thesis":
            raise ValueError(
                f"fail_at 'assembly' with protocol {p.protocol!r}: the baselines take "
                "failures at rest only"
            )
        if p.fail_at == "assembly" and p.mode == "spatial":
            raise ValueError(
                "fail_at 'assembly' with mode 'spatial': spatial mode's failures strike at rest"
            )
        arrival_times = [e.t for e in script if e.arrive is not None]
        if p.sequential:
            arrival_times = [len(waiting) * p.arrival_interval]
        window = assembly_window(arrival_times, n_free + 1, float(p.latency))
        super().__init__(rng=p.rng)
        self.timeline = Timeline(script, waiting, self.formation)
        self.spacing = float(p.spacing)
        self.latency = float(p.latency)
        self.latency_model = p.latency_model
        self.formation_velocity = float(p.formation_velocity)
        self.timed_moves = bool(p.timed_moves)
        self.n_arrivals = n_free
        self.arrival_interval = float(p.arrival_interval)
        # Mesa 3.5.1 grows the space by round(0.2 n) rows, which is 0 below 3 agents: start
        # with room for at least 8 so that agents added later always fit.
        self.space = FormationSpace(self.spacing, self.random, max(self.n_arrivals + 1, 8))
        sampler = make_latency_sampler(self, self.latency, p.latency_model)
        self.network = Network(
            self,
            sampler,
            self._deliver,
            self.after_batch,
            constant_latency=self.latency if p.latency_model == "constant" else None,
        )
        if loss > 0:
            self.network.reliable = ReliableLinks(self, loss, sampler, self.latency)
        clock = partial(time_of, self)  # (a partial, not a lambda: a deep copy reads its own)
        self.ledger = Ledger(clock)
        self.rest = Rest(clock, self.network, self.timeline.orders, self.stalled_agents)
        self.failures = Failures(self, beacon_period, beacon_timeout)
        drawn: list[ScriptEvent] = []
        for kind, count in (("fail", p.failures), ("leave", p.leaves)):
            for _ in range(count):
                if p.fail_at == "rest":
                    self.failures.requests.append(
                        Request(kind, Selector(p.fail_target), after_assembly=True, at_rest=True)
                    )
                    continue
                t = float(self.rng.uniform(0.0, window))  # (section 11: "fail_at")
                drawn.append(ScriptEvent(t, **{kind: Selector(p.fail_target)}))
        for event in sorted(drawn, key=lambda e: e.t):
            self.timeline.insert(event)
        script = sorted([*script, *drawn], key=lambda e: e.t)
        if p.trace:
            self.network.trace = []
        self.event_loop = EventLoop(self, FormationModel.step)
        self.frame = Frame(clock, self.heading, self.spacing, self.formation_velocity)
        self.time_to_rest: float | None = None
        self._arrival_check = -1.0  # when a sequential arrival waiting on moves looks again
        self._last_observed: tuple = ()

        self.engine = engine_class(self)
        leader = self.engine.agent_class(self, self.frame.start.copy())
        leader.SF = Status.IN_FORMATION
        leader.R = Role.LEADER
        leader.offset = [0.0, 0.0]
        self.ledger.found(leader)
        self.protocol = p.protocol  # issue 16: "thesis" is the rule table, the others baselines
        if p.protocol == "thesis":
            self.controller = Controller(self.network.send, self.ledger, balance_first)
        else:
            self.controller = make_controller(p.protocol, self.network.send, self.ledger)
        self.mode = p.mode
        self.spatial = Spatial(self, spatial, n_free) if p.mode == "spatial" else None
        rest = self.rest  # what holds a run open, in the order not_at_rest names it
        rest.hold("scripted events still to come", self._script_holds)
        rest.hold("switch orders waiting for a leader", self._orders_hold)
        rest.hold(
            "a failure or leave waiting for the next rest, or its heal under way",
            self._departures_hold,
        )
        rest.hold(rest.motion_reason, self._engine_holds)
        if self.spatial is not None:
            self.ledger.on_join.append(self.spatial.note_join)
            rest.hold(self.spatial.unrest, self._spatial_holds, protocol=False)

        for t in sorted({e.t for e in script}):
            self.schedule_event(self.run_script, at=t)
        if self.timeline.waiting:
            self.schedule_event(self._maybe_next_arrival, at=0.0)
        self.datacollector = DataCollector(
            model_reporters={
                "members": lambda m: len(m.members),
                "messages_total": lambda m: m.network.total,
                "balance_maneuvers": "balance_maneuvers",
                "leader_reassignments": "leader_reassignments",
                "switches": "switches",
                "joins_left": "joins_left",
                "joins_right": "joins_right",
                "time_to_rest": "time_to_rest",
            }
        )
        self.running = True

    # --- what holds the run open (model.engine.rest; bound methods, so a copy asks itself) ---
    def _script_holds(self) -> bool:
        return self.timeline.busy

    def _orders_hold(self) -> bool:
        return bool(self.timeline.orders)

    def _departures_hold(self) -> bool:
        return self.failures.busy

    def _engine_holds(self) -> bool:
        return self.engine.busy

    def _spatial_holds(self) -> bool:
        return not self.spatial.idle()

    @property
    def network(self) -> Network:
        """The message network (replaceable: the explorer puts its own FIFO channels here)."""
        return self._network

    @network.setter
    def network(self, network: Network) -> None:
        self._network = network
        rest = self.__dict__.get("rest")
        if rest is not None:  # "no message in flight" asks the network in place now
            rest.network = network

    @property
    def last_observed(self) -> tuple:
        """What the last data-collection row saw: members, balances, switches, running."""
        return self._last_observed

    @last_observed.setter
    def last_observed(self, value: tuple) -> None:
        self._last_observed = value

    @property
    def waves(self) -> MessageEngine | None:
        """The wave engine, when it runs this model (``engine``'s object otherwise)."""
        return self.engine if self.engine.name == "waves" else None

    def note_motion(self, end: float) -> None:
        """A protocol action under way (a timed move, an applied wave) ends at this time."""
        self.rest.note_motion(end)

    # --- construction ----------------------------------------------------------------
    @classmethod
    def from_scenario(
        cls, source: Mapping[str, Any] | str | Path, rng: int | None = None, **overrides: Any
    ) -> FormationModel:
        """A model driven by a scenario dict or JSON file."""
        kwargs = read_scenario(source)
        kwargs.update(overrides)
        return cls(rng=rng, **kwargs)

    @staticmethod
    def _script_from(
        n_agents: int | None,
        arrival: str | None,
        interval: float,
        switches: Sequence[str | tuple[str, float]],
        events: Sequence[Mapping[str, Any] | ScriptEvent] | None,
    ) -> list[ScriptEvent]:
        if events is not None:
            if n_agents is not None or arrival is not None:
                raise ValueError(
                    "events given together with n_agents or arrival: "
                    "a scenario's events already say who arrives when"
                )
            script = parse_events(events)
        else:
            n = WITHOUT_EVENTS["n_agents"] if n_agents is None else n_agents
            check_value("n_agents", n)  # (the table's check: at most MAX_AGENTS)
            policy = WITHOUT_EVENTS["arrival"] if arrival is None else arrival
            script = generated_arrivals(int(n), policy, interval)
        if isinstance(switches, str):
            switches = [switches]
        if not isinstance(switches, Sequence) or isinstance(switches, bytes | bytearray):
            raise ValueError(
                f"switches {switches!r}: expected a list of switch orders, e.g. ['line@60']"
            )
        for i, spec in enumerate(switches):
            target, t = parse_switch(spec, f"switches[{i}]")
            script.append(ScriptEvent(float(t), switch=target))
        return sorted(script, key=lambda e: e.t)

    # --- the scripted environment ---------------------------------------------------------
    def run_script(self) -> None:
        """Bring in the free agents, switch orders, failures and leaves due now."""
        # Every event takes effect at its time, a heal under way or not (section 11).
        timeline = self.timeline
        while (event := timeline.due(self.time)) is not None:
            if event.arrive is not None:
                timeline.next_arrival_due = False
                self._arrive(event.arrive)
            elif event.fail is not None or event.leave is not None:
                kind = "fail" if event.fail is not None else "leave"
                self.failures.request(kind, event.fail or event.leave)
            else:
                timeline.order(event.switch)
        self._deliver_orders()
        self._maybe_next_arrival()

    def _arrive(self, selector: Selector) -> None:
        """A free agent appears next to a member and discovers it (row b)."""
        if not self.members:  # dissolved, not founded again yet: it waits with the others
            nobody = self.leader_agent  # (free now: discover files the newcomer to rejoin)
            self.discover(self.engine.agent_class(self, nobody.position.copy()), nobody)
            return
        member = self.resolve(selector)
        angle = float(self.rng.uniform(0.0, 2.0 * math.pi))
        spot = member.position + SPAWN_DISTANCE * self.spacing * np.array(
            [math.cos(angle), math.sin(angle)]
        )
        self.discover(self.engine.agent_class(self, spot), member)

    def discover(self, agent: FormationAgent, member: FormationAgent) -> None:
        """A free agent meets a member and starts the Discovered-agent negotiation (row b)."""
        agent.join_index = self.ledger.arrivals
        agent.arrival_time = self.time
        if member.SF is not Status.IN_FORMATION:  # it just failed or left: nobody is there
            self.ledger.arrivals += 1
            self.ledger.dissolve(agent)  # it meets the formation later (section 11)
            return
        agent.met = self.engine.place_of(member)
        agent.meeting = member
        self.ledger.arrivals += 1
        if self.engine.join(agent, member):
            return
        cause = ("join", agent.join_index)
        self.controller.fire(agent, Message(Signal.DISCOVERED, member, agent, cause))

    def resolve(self, selector: Selector) -> FormationAgent:
        """The member a selector names, as the formation stands now."""
        if selector.name == "random":
            return self.members[int(self.rng.integers(len(self.members)))]
        if selector.name == "leader":
            return self.leader_agent
        if selector.name == "side":
            return self.engine.walk(selector.side, selector.index)
        side = "left" if selector.name == "left_end" else "right"
        return self.engine.walk(side, len(self.members))

    def _deliver(self, message: Message) -> None:
        """Hand a message to the controller; one to a gone or dissolved agent is lost, and one
        from an agent its receiver took for failed is dropped (section 11)."""
        receiver, sender = message.receiver, message.sender
        if receiver.idle or receiver.unique_id in self.failures.gone:
            if sender is not None:
                sender.lost_to.add(receiver.unique_id)
            return
        if receiver.dead and sender is not None and sender.unique_id in receiver.dead:
            return
        if self.failures.healing:
            self.failures.touched.add(receiver)  # (its links may now name a lost agent)
        if message.signal is Signal.LEAVE:
            self.failures.check_link(sender, receiver)  # mail still on its way to the leaver
            receiver.dead.add(sender.unique_id)  # it knows the leaver is gone
        self.controller.deliver(message)

    def deliver_message(self, message: Message) -> None:
        """Hand one message to its receiver as the network does (the explorer's channels)."""
        self._deliver(message)

    def after_call(self) -> None:
        """After an outside call (a fault, an order): orders to the leader, the next arrival."""
        self._deliver_orders()
        self._maybe_next_arrival()

    def after_batch(self) -> None:
        """After each delivery batch: heals and departures, switch orders, the next arrival."""
        self.failures.poll()
        self._deliver_orders()
        self._maybe_next_arrival()

    def _maybe_next_arrival(self) -> None:
        """Sequential mode: once all is quiet, the next free agent comes after the interval."""
        timeline = self.timeline
        rest = self.rest
        if (
            timeline.waiting
            and not timeline.next_arrival_due
            and rest.messages_quiet()
            and not self.failures.healing
        ):
            if rest.moving():
                # Quiet but for timed moves: look again when they end (nothing else would:
                # no delivery or script event comes; sequential timed runs used to stall here).
                # The wave engine's episodes end in a delivery batch of their own.
                if not self.engine.busy and self._arrival_check != rest.motion_end:
                    self._arrival_check = rest.motion_end
                    self.schedule_event(self._maybe_next_arrival, at=rest.motion_end)
                return
            due = self.time + self.arrival_interval
            timeline.insert(ScriptEvent(due, arrive=timeline.waiting.popleft()))
            timeline.next_arrival_due = True
            self.schedule_event(self.run_script, at=due)

    def arrive_now(self, selector: str | Mapping[str, Any] = "random") -> None:
        """Bring one more free agent in now, meeting the member the selector names."""
        selector = parse_selector(selector, "arrive_now")
        self.engine.check_idle("arrive_now")
        self._arrive(selector)
        self.n_arrivals += 1
        self._called_at()

    def member_departs(self, agent: FormationAgent) -> None:
        """Graceful leave of this member now, whatever is in flight."""
        self.engine.check_idle("member_departs")
        if agent not in self.members:
            who = getattr(agent, "unique_id", agent)
            raise ValueError(f"member_departs(agent {who!r}): expected a member of the formation")
        if len(self.members) < 2:
            raise ValueError("member_departs: the formation's last member cannot leave")
        self._called_at()
        self.failures.request("leave", agent)

    def member_fails(self, agent: FormationAgent) -> None:
        """This member (or newcomer still negotiating) stops now, whatever it was relaying."""
        self.engine.check_idle("member_fails")
        known = isinstance(agent, FormationAgent) and not self.failures.is_gone(agent)
        negotiating = known and agent.SF is Status.FREE and agent.meeting is not None
        if not known or (agent not in self.members and not negotiating):
            who = getattr(agent, "unique_id", agent)
            raise ValueError(
                f"member_fails(agent {who!r}): expected a member or a newcomer negotiating"
            )
        if agent in self.members and len(self.members) < 2:
            raise ValueError("member_fails: the formation's last member cannot fail")
        self._called_at()
        self.failures.request("fail", agent)

    def order_switch(self, formation: str) -> None:
        """Tell the leader now to switch to another formation (runs on at the next step)."""
        target = parse_formation(formation)
        self.engine.check_idle(f"order_switch({str(target)!r})")
        timeline = self.timeline
        try:
            check_switch_sequence(
                timeline.ordered_formation,
                [ScriptEvent(self.time, switch=target), *timeline.later_switches()],
            )
        except ValueError as exc:
            raise ValueError(f"order_switch({str(target)!r}) at t={self.time:g}: {exc}") from None
        timeline.order(target)
        self._deliver_orders()
        self._called_at()

    def _called_at(self) -> None:
        """An event given by a call (arrive_now, order_switch, member_departs): run on from it.

        The default horizon counts from it, so a call after long idle time is not cut short.
        """
        self.timeline.last_scripted = max(self.timeline.last_scripted, self.time)
        self.running = True

    def _deliver_orders(self) -> None:
        """Hand pending switch orders to the leader once there is one (not mid hand-over)."""
        orders = self.timeline.orders
        if not orders:
            return
        leader = self.leader_agent
        if leader.is_leader:
            given = list(orders)
            orders.clear()
            self.engine.give_orders(leader, given, self.controller)

    # --- the account the rules keep (model.protocol.ledger), as the model's attributes ----
    @property
    def members(self) -> list[FormationAgent]:
        """The members of the formation, in the order they joined (the initial leader first)."""
        return self.ledger.members

    @property
    def leader_agent(self) -> FormationAgent:
        """The member that holds the leader role now (or last held it, mid hand-over)."""
        return self.ledger.leader

    @property
    def joins(self) -> dict[int, dict[str, Any]]:
        """Every join so far, by arrival index."""
        return self.ledger.joins

    @property
    def balance_maneuvers(self) -> int:
        """Balance maneuvers started."""
        return self.ledger.balance_maneuvers

    @property
    def leader_reassignments(self) -> int:
        """Times the leader role moved (balances and heals)."""
        return self.ledger.leader_reassignments

    @property
    def joins_left(self) -> int:
        """Joins on the left side."""
        return self.ledger.joins_left

    @property
    def joins_right(self) -> int:
        """Joins on the right side."""
        return self.ledger.joins_right

    @property
    def switches(self) -> int:
        """Switch waves the leader sent."""
        return self.ledger.switches

    # --- frame (model.world.frame) ------------------------------------------------------
    def frame_origin(self) -> np.ndarray:
        """The formation frame's origin now: it travels along the heading at fv."""
        return self.frame.origin()

    def frame_offset_of_world(self, point: np.ndarray) -> tuple[float, float]:
        """A world point as a frame offset in units of d."""
        return self.frame.offset_of_world(point)

    # --- running --------------------------------------------------------------------------
    def _observed(self) -> tuple:
        return (
            len(self.members),
            self.balance_maneuvers,
            self.switches,
            self.running,
        )

    def step(self) -> None:
        """The data-collection tick (a row only when something changed); stops at rest."""
        observed = self._observed()
        if observed != self._last_observed:
            self.datacollector.collect(self)
            self._last_observed = observed
        spatial = self.spatial
        if (
            spatial is not None
            and self.running
            and self.rest.protocol_quiet()
            and spatial.stranded()
        ):
            self.running = False  # nothing will ever change again: the run ends here
        if self.quiescent():
            rested = self.time_to_rest
            self.running = False
            self.time_to_rest = max(
                self.network.last_delivery,
                self.timeline.last_run,
                self.rest.motion_end,
                0.0 if self.spatial is None else self.spatial.motion_end,
            )
            if self._observed() != self._last_observed or self.time_to_rest != rested:
                self.datacollector.collect(self)  # the rest's row, once: not again every tick
                self._last_observed = self._observed()

    def idle_until(self) -> float:
        """The first time at which a tick could act with no event before it (inf if none).

        Between events only the ends of moves under way change what ``step()`` sees.
        """
        now = time_of(self)  # (model.time without its descriptor: once per tick)
        end = self.rest.motion_end
        wake = end if end > now else math.inf
        if self.spatial is not None and now < self.spatial.motion_end < wake:
            wake = self.spatial.motion_end
        return wake

    def run_for(self, duration: float) -> None:
        """Run the model for ``duration`` time units (a finite number >= 0)."""
        super().run_for(check_number(duration, "run_for duration"))

    def run_until(self, end_time: float) -> None:
        """Run the model until ``end_time`` (a finite number >= 0; a past time does nothing)."""
        super().run_until(check_number(end_time, "run_until end_time"))

    def _advance_time(self, until: float) -> None:
        """Mesa's clock advance (step, run_until, run_for), run by the model's event loop."""
        if until > CLOCK_LIMIT and until > self.time:
            check_clock(until, "run_until / run_for to", CLOCK_LIMIT)
        if until <= self.time or self.event_loop.active:
            super()._advance_time(until)
            return
        with self.event_loop as loop:
            loop.advance(until)

    def quiescent(self) -> bool:
        """No message in flight, no scripted event left, no order waiting, no action under way."""
        return self.rest.quiet()

    def unrest(self) -> str | None:
        """Why the model is not at rest, in one line; None when it is."""
        if self.at_rest():
            return None
        spatial = None if self.spatial is None else self.spatial.unrest()
        if spatial is not None and spatial.startswith(("out_of_range", "blocked_slot")):
            return spatial  # (the outcomes that no amount of time resolves come first)
        return self.rest.why_not()

    def stalled_agents(self) -> list[FormationAgent]:
        """Agents still keeping mail or waiting on something (none once at rest)."""
        gone = self.failures.gone
        return [a for a in self.agents if a.unique_id not in gone and a.waiting]

    def at_rest(self) -> bool:
        """Quiescent and no agent waiting on anything."""
        return self.rest.at_rest()

    def default_max_time(self) -> float:
        """A generous horizon: the last scripted event plus many formation-wide waves."""
        # In spatial mode the heals follow timeouts, which may recur without end (a slot in an
        # obstacle of a formation that stands): they do not move the horizon.
        timeline = self.timeline
        done = timeline.last_scripted
        if self.spatial is None:
            done = max(done, timeline.last_run)
        events = timeline.events  # (asked twice a tick: no call for the last one's time)
        last = max(done, events[-1].t if events else 0.0)
        n = self.n_arrivals + 1
        horizon = last + 200.0 * self.latency * (n + 10) + self.rest.motion_end
        if self.spatial is not None:
            horizon += self.spatial.horizon()
        return min(horizon, CLOCK_LIMIT)

    def run_to_rest(
        self, max_time: float | None = None, time_limit: float | None = None
    ) -> dict[str, Any]:
        """Run until the formation is at rest (or max_time) and return the snapshot.

        Without max_time the horizon is generous and follows the arrivals and moves still to
        come. ``time_limit`` (wall seconds) raises TimeoutError when passed.
        """
        if max_time is not None:
            check_clock(check_number(max_time, "max_time"), "max_time", CLOCK_LIMIT)
        deadline = None
        if time_limit is not None:
            deadline = time.perf_counter() + check_number(time_limit, "time_limit", strict=True)
        horizon = self.default_max_time if max_time is None else lambda: max_time
        with self.event_loop as loop:
            in_time = loop.run(horizon, deadline)  # step() after step(), inside the loop
        if not in_time:
            raise TimeoutError(f"time limit {time_limit:g} s reached at model time {self.time:g}")
        if not self.running and not self.at_rest() and not self._stranded_end():
            stuck = [a.unique_id for a in self.stalled_agents()]
            raise ProtocolError(f"the formation stalled with agents {stuck} still waiting")
        return self.snapshot()

    def _stranded_end(self) -> bool:
        """The run stopped because every searcher left is out of range for good."""
        return (
            self.spatial is not None
            and bool(self.spatial.stranded())
            and self.rest.protocol_quiet()
        )

    # --- results ---------------------------------------------------------------------------
    def sync_positions(self) -> None:
        """Write every agent's current world position into the continuous space."""
        for agent in self.agents:
            agent.sync_position()

    def snapshot(self) -> dict[str, Any]:
        """A JSON-ready record of who sits where, who leads, and what it cost."""
        self.sync_positions()
        gone = self.failures.gone
        agents = sorted(
            (a for a in self.agents if a.unique_id not in gone), key=lambda a: a.unique_id
        )
        leader = self.leader_agent
        snap: dict[str, Any] = {
            "schema": SNAPSHOT_SCHEMA,
            "time": self.time,
            "at_rest": self.at_rest(),
            "formation": str(leader.F),
            "mode": self.mode,
            "spacing": self.spacing,
            "heading": [self.heading[0], self.heading[1]],
            "agents": [
                {
                    "id": a.unique_id,
                    "role": str(a.public_role),
                    "left": None if a.left_n is None else a.left_n.unique_id,
                    "right": None if a.right_n is None else a.right_n.unique_id,
                    "pos": [float(a.position[0]), float(a.position[1])],
                }
                for a in agents
            ],
        }
        errors = [e for e in slot_errors(snap).values()]
        known = [e for e in errors if e is not None]
        complete = len(known) == len(errors) and known
        by_cause = self.network.by_cause
        joins = [{**self.joins[k], "messages": by_cause[("join", k)]} for k in sorted(self.joins)]
        snap["metrics"] = {
            "joins": len(joins),
            "joins_left": sum(1 for j in joins if j["side"] == "left"),
            "joins_right": sum(1 for j in joins if j["side"] == "right"),
            "balance_maneuvers": self.balance_maneuvers,
            "leader_reassignments": self.leader_reassignments,
            "switches": self.switches,
            "messages_total": self.network.total,
            "messages_by_signal": dict(sorted(self.network.by_signal.items())),
            "max_messages_per_agent": max(self.network.received.values(), default=0),
            "time_to_rest": self.time_to_rest,
            "shape_error_max": max(known) if complete else None,
            "shape_error_mean": sum(known) / len(known) if complete else None,
            **(SPATIAL_METRICS if self.spatial is None else self.spatial.metrics()),
            **self.failures.metrics(),
        }
        snap["joins"] = joins
        snap["heals"] = [dict(h) for h in self.failures.heals]
        partition = self.failures.partition(snap["at_rest"])
        snap["metrics"]["partitions"] = 0 if partition is None else len(partition["pieces"])
        if partition is not None:  # never silently two formations (section 11)
            snap["partition"] = partition
        if not snap["at_rest"]:  # why not, in one line (docs/protocol.md section 8)
            snap["not_at_rest"] = self.unrest()
        if self.spatial is not None and self.spatial.p.obstacles:
            snap["obstacles"] = [o.to_json() for o in self.spatial.p.obstacles]
        return snap


FormationModel.__init__.__signature__ = signature()
FormationModel.__init__.__annotations__ = annotations()
FormationModel.__doc__ = docstring(FormationModel.__doc__.rstrip())
