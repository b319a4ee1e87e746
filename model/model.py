"""FormationModel: identical agents self-organise into a line, column or wedge (Mesa events)."""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from mesa import DataCollector, Model

from model.engine.clock import CLOCK_LIMIT, check_clock
from model.engine.eventloop import EventLoop
from model.engine.network import LATENCY_MODELS, Network, make_latency_sampler
from model.engine.reliable import ReliableLinks, check_loss
from model.engine.waves import WaveEngine, check_engine
from model.modes.failures import Failures, Request, check_beacons, check_generated, check_losses
from model.modes.script import (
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
from model.modes.spatial import Spatial, check_spatial
from model.protocol.agents import FormationAgent
from model.protocol.baselines import check_protocol, make_controller
from model.protocol.chain import chain_place
from model.protocol.controller import Controller, ProtocolError
from model.protocol.ledger import Ledger
from model.protocol.messages import Message
from model.protocol.state import Formation, Role, Signal, Status
from model.scenario import read_scenario
from model.world.geometry import check_scale, right_vector, unit_heading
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

    Args:
        n_agents: total number of agents N, the initial leader included (default 11, the
            thesis's scenario); not with ``events``.
        formation: the shape F the initial leader is given: ``line``, ``column`` or ``wedge``.
        arrival: which member each free agent meets: ``random``, ``leader``, ``left_end``,
            ``right_end`` or ``alternate_ends``; not with ``events``.
        arrival_interval: time between arrivals; 0 brings every agent at t = 0.
        latency: message latency (mean, for the random models), > 0.
        latency_model: ``constant``, ``uniform`` (0.5 to 1.5 latency) or ``exponential``.
        spacing: the distance d between neighbouring slots, > 0.
        heading: the formation's heading, a 2-vector.
        switches: switch orders ``"FORMATION@T"`` given to the leader, e.g. ``["line@200"]``.
        events: explicit scenario events (see ``model.modes.script``) instead of the generated ones.
        sequential: each generated arrival waits until the formation is at rest, then
            ``arrival_interval`` more: joins one at a time, as in the thesis, with no idle time.
        formation_velocity: fv, the formation's speed along its heading (0: it stays put).
        timed_moves: actions take distance / fv instead of completing at once (needs fv > 0).
        mode: ``scripted`` (arrivals by policy or events) or ``spatial`` (free agents scattered
            in the workspace find the formation by its HELLO beacons; docs/protocol.md 10).
            The keywords from searching_velocity to recovery_timeout are used in spatial mode only.
        searching_velocity: sv, the free agents' speed (> fv in spatial mode, section 4.1).
        beacon_period: time between the members' HELLO beacons (search, and failure detection).
        beacon_range: distance within which a beacon is heard (world units).
        workspace: side of the square, centred on the meeting point, agents scatter in.
        contact_range: a free agent this close to a member discovers it (row b).
        obstacles: circles ``{"circle": [x, y, r]}`` and rectangles
            ``{"rect": [x0, y0, x1, y1]}`` in world coordinates (section 3.4).
        recovery_timeout: the threshold time t of section 3.4: a member still detouring
            after it leaves the chain gracefully and looks for the formation again.
        loss: probability in [0, 0.5) that a transmission is lost (links resend, see
            ``model.engine.reliable``).
        beacon_timeout: a neighbour silent for this long (> beacon_period; default 2.5 periods)
            is taken for failed.
        failures, leaves: members that fail / leave gracefully, one at a time, once the
            formation has assembled (at least one member must remain).
        fail_target: whom those failures and leaves hit: ``random``, ``leader``,
            ``left_end`` or ``right_end``.
        trace: keep a record of every message sent (``model.network.trace``).
        rng: seed of the model's random number generator.
        engine: ``messages`` (every message delivered) or ``waves`` (joins that overlap
            nothing applied in bulk, same results; docs/protocol.md section 12).
        protocol: ``thesis`` (the rule table), or a baseline of Table 4.1: ``assigned``,
            ``friends`` or ``templates`` (docs/baselines.md).
    """

    def __init__(
        self,
        n_agents: int | None = None,
        formation: str = "wedge",
        arrival: str | None = None,
        arrival_interval: float = 20.0,
        latency: float = 1.0,
        latency_model: str = "constant",
        spacing: float = 1.0,
        heading: Sequence[float] = (0.0, 1.0),
        switches: Sequence[str | tuple[str, float]] = (),
        events: Sequence[Mapping[str, Any] | ScriptEvent] | None = None,
        sequential: bool = False,
        formation_velocity: float = 0.0,
        timed_moves: bool = False,
        mode: str = "scripted",
        searching_velocity: float = 1.0,
        beacon_period: float = 1.0,
        beacon_range: float = 30.0,
        workspace: float = 20.0,
        contact_range: float = 1.0,
        obstacles: Sequence[Mapping[str, Sequence[float]]] = (),
        recovery_timeout: float = 60.0,
        loss: float = 0.0,
        beacon_timeout: float | None = None,
        failures: int = 0,
        leaves: int = 0,
        fail_target: str = "random",
        trace: bool = False,
        rng: int | None = None,
        engine: str = "messages",
        protocol: str = "thesis",
    ) -> None:
        self.formation = parse_formation(formation)
        check_clock(check_number(latency, "latency", strict=True), "latency")
        check_scale(check_number(spacing, "spacing", strict=True), "spacing")
        check_clock(check_number(arrival_interval, "arrival_interval"), "arrival_interval")
        check_scale(check_number(formation_velocity, "formation_velocity"), "formation_velocity")
        if latency_model not in LATENCY_MODELS:
            raise ValueError(
                f"latency_model {latency_model!r}: expected one of {', '.join(LATENCY_MODELS)}"
            )
        if timed_moves and formation_velocity <= 0:
            raise ValueError(
                f"timed_moves=True with formation_velocity {formation_velocity!r}: "
                "timed moves need formation_velocity > 0"
            )
        self.heading = unit_heading(heading)
        if not isinstance(timed_moves, bool):
            raise ValueError(f"timed_moves {timed_moves!r}: expected true or false")
        if not isinstance(trace, bool):
            raise ValueError(f"trace {trace!r}: expected true or false")
        self.engine = check_engine(engine, latency_model, timed_moves, trace, mode)
        if rng is not None and (isinstance(rng, bool) or not isinstance(rng, int)):
            raise ValueError(f"rng {rng!r}: expected an integer seed or None")
        beacon_period, beacon_timeout = check_beacons(beacon_period, beacon_timeout)
        spatial = check_spatial(
            mode,
            searching_velocity,
            beacon_period,
            beacon_range,
            workspace,
            contact_range,
            obstacles,
            recovery_timeout,
            formation_velocity,
        )
        if mode == "spatial":
            for name, value in (("arrival", arrival), ("events", events)):
                if value is not None:
                    raise ValueError(
                        f"{name} given with mode 'spatial': free agents find the formation "
                        "themselves; give n_agents only"
                    )
            if sequential:
                raise ValueError("sequential=True with mode 'spatial': arrivals are not scripted")
            arrival = "leader"
        script = self._script_from(n_agents, arrival, arrival_interval, switches, events)
        n_free = sum(1 for e in script if e.arrive is not None)
        loss = check_loss(loss)
        check_generated(failures, leaves, fail_target)
        departures = [e for e in script if e.fail is not None or e.leave is not None]
        # protocol (issue 16): a baseline refuses in one line what it cannot do
        switched = any(e.switch is not None for e in script)
        protocol = check_protocol(
            protocol, engine=engine, mode=mode, failures=failures, leaves=leaves,
            departures=len(departures), switches=switched, loss=loss, latency_model=latency_model,
        )  # fmt: skip
        check_losses(len(departures) + failures + leaves, n_free)
        if engine == "waves" and (loss or failures or leaves or departures):
            raise ValueError(
                "engine 'waves' with message loss, failures or leaves: the wave engine "
                "applies loss-free joins only; use engine 'messages'"
            )
        if mode == "spatial":
            script = [e for e in script if e.arrive is None]
        if script and script[-1].t > CLOCK_LIMIT / 4:
            check_clock(script[-1].t, "the last scripted event's time", CLOCK_LIMIT / 4)
        check_switch_sequence(self.formation, script)
        if not isinstance(sequential, bool):
            raise ValueError(f"sequential {sequential!r}: expected true or false")
        if sequential and events is not None:
            raise ValueError("sequential=True with events: scenario events give their own times")
        waiting = [e.arrive for e in script if sequential and e.arrive is not None]
        if sequential:
            script = [e for e in script if e.arrive is None]
        self._ordered_formation = self.formation  # the shape of the last order given so far

        super().__init__(rng=rng)
        self.waves = WaveEngine(self) if self.engine == "waves" else None
        self.spacing = float(spacing)
        self.latency = float(latency)
        self.formation_velocity = float(formation_velocity)
        self.timed_moves = bool(timed_moves)
        self.n_arrivals = n_free
        self.arrival_interval = float(arrival_interval)
        self._waiting_arrivals: deque[Selector] = deque(waiting)
        self._next_arrival_due = False
        # Mesa 3.5.1 grows the space by round(0.2 n) rows, which is 0 below 3 agents: start
        # with room for at least 8 so that agents added later always fit.
        self.space = FormationSpace(self.spacing, self.random, max(self.n_arrivals + 1, 8))
        sampler = make_latency_sampler(self, self.latency, latency_model)
        self.network = Network(
            self,
            sampler,
            self._deliver,
            self._after_batch,
            constant_latency=self.latency if latency_model == "constant" else None,
        )
        if loss > 0:
            self.network.reliable = ReliableLinks(self, loss, sampler, self.latency)
        self.failures = Failures(self, beacon_period, beacon_timeout)
        for kind, count in (("fail", failures), ("leave", leaves)):
            for _ in range(count):
                self.failures.requests.append(
                    Request(kind, Selector(fail_target), after_assembly=True)
                )
        if trace:
            self.network.trace = []
        self.event_loop = EventLoop(self, FormationModel.step)
        self._origin = np.zeros(2)
        self._motion_end = 0.0
        self._last_script_time = 0.0
        self._last_scripted = 0.0  # the last scripted event run (not heals: the horizon's base)
        self._pending_orders: list[Formation] = []
        self._arrivals_made = 0
        self.time_to_rest: float | None = None
        self._last_observed: tuple = ()

        leader = FormationAgent(self, self._origin.copy())
        leader.SF = Status.IN_FORMATION
        leader.R = Role.LEADER
        leader.offset = [0.0, 0.0]
        self.ledger = Ledger(lambda: self.time, leader)
        self.protocol = protocol  # issue 16: "thesis" is the rule table, the others baselines
        if protocol == "thesis":
            self.controller = Controller(self.network.send, self.ledger)
        else:
            self.controller = make_controller(protocol, self.network.send, self.ledger)
        self.mode = mode
        self.spatial = Spatial(self, spatial, n_free) if mode == "spatial" else None
        if self.spatial is not None:
            self.ledger.on_join.append(self.spatial.note_join)

        self._script = deque(script)
        for t in sorted({e.t for e in script}):
            self.schedule_event(self._run_script, at=t)
        if self._waiting_arrivals:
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
            n = 11 if n_agents is None else n_agents
            check_number(n, "n_agents", minimum=1, integer=True)
            script = generated_arrivals(int(n), "random" if arrival is None else arrival, interval)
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
    def _run_script(self) -> None:
        """Bring in the free agents, switch orders, failures and leaves due now."""
        # Events wait while a heal is under way (docs/protocol.md section 11).
        while self._script and self._script[0].t <= self.time and not self.failures.healing:
            event = self._script.popleft()
            self._last_script_time = self._last_scripted = self.time
            if event.arrive is not None:
                self._next_arrival_due = False
                self._arrive(event.arrive)
            elif event.fail is not None or event.leave is not None:
                kind = "fail" if event.fail is not None else "leave"
                self.failures.request(kind, event.fail or event.leave)
            else:
                self._ordered_formation = event.switch
                self._pending_orders.append(event.switch)
        self._deliver_orders()
        self._maybe_next_arrival()

    def _arrive(self, selector: Selector) -> None:
        """A free agent appears next to a member and discovers it (row b)."""
        member = self.resolve(selector)
        angle = float(self.rng.uniform(0.0, 2.0 * math.pi))
        spot = member.position + SPAWN_DISTANCE * self.spacing * np.array(
            [math.cos(angle), math.sin(angle)]
        )
        self.discover(FormationAgent(self, spot), member)

    def discover(self, agent: FormationAgent, member: FormationAgent) -> None:
        """A free agent meets a member and starts the Discovered-agent negotiation (row b)."""
        agent.join_index = self._arrivals_made
        agent.arrival_time = self.time
        agent.met = (None if self.waves is None else self.waves.place_of(member)) or chain_place(
            self, member
        )
        self._arrivals_made += 1
        if self.waves is not None and self.waves.try_join(agent, member):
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
            return self._walk(selector.side, selector.index)
        return self._walk("left" if selector.name == "left_end" else "right", len(self.members))

    def _walk(self, side: str, steps: int) -> FormationAgent:
        found = None if self.waves is None else self.waves.walk(side, steps)
        if found is not None:
            return found
        current = self.leader_agent
        for _ in range(min(steps, len(self.members))):
            nxt = current.neighbour(side)
            if nxt is None or nxt.SF is Status.FREE:
                break
            current = nxt
        return current

    def _deliver(self, message: Message) -> None:
        """Hand a message to the controller; one addressed to a gone member is lost."""
        if not self.failures.is_gone(message.receiver):
            self.controller.deliver(message)

    def _after_batch(self) -> None:
        """After each delivery batch: heals and departures, switch orders, the next arrival."""
        self.failures.poll()
        self._deliver_orders()
        self._maybe_next_arrival()

    def _maybe_next_arrival(self) -> None:
        """Sequential mode: once all is quiet, the next free agent comes after the interval."""
        if (
            self._waiting_arrivals
            and self.network.idle
            and not self._next_arrival_due
            and not self.failures.healing
            and not self._pending_orders
            and self.time >= self._motion_end
        ):
            due = self.time + self.arrival_interval
            self._insert_script_event(ScriptEvent(due, arrive=self._waiting_arrivals.popleft()))
            self._next_arrival_due = True
            self.schedule_event(self._run_script, at=due)

    def _insert_script_event(self, event: ScriptEvent) -> None:
        """File an event into the script after every event due no later than it."""
        index = next((i for i, e in enumerate(self._script) if e.t > event.t), len(self._script))
        self._script.insert(index, event)

    def arrive_now(self, selector: str | Mapping[str, Any] = "random") -> None:
        """Bring one more free agent in now, meeting the member the selector names."""
        selector = parse_selector(selector, "arrive_now")
        if self.waves is not None:
            self.waves.check_idle("arrive_now")
        if self.failures.healing:  # it waits for the heal, like a scripted arrival
            self._insert_script_event(ScriptEvent(self.time, arrive=selector))
        else:
            self._arrive(selector)
        self.n_arrivals += 1
        self._called_at()

    def member_departs(self, agent: FormationAgent) -> None:
        """Graceful leave of this member now, or at the next rest if the formation is busy."""
        if agent not in self.members:
            who = getattr(agent, "unique_id", agent)
            raise ValueError(f"member_departs(agent {who!r}): expected a member of the formation")
        self._called_at()
        self.failures.request("leave", agent)

    def order_switch(self, formation: str) -> None:
        """Tell the leader now to switch to another formation (runs on at the next step)."""
        target = parse_formation(formation)
        if self.waves is not None:
            self.waves.check_idle(f"order_switch({str(target)!r})")
        later = [e for e in self._script if e.switch is not None]
        try:
            check_switch_sequence(
                self._ordered_formation, [ScriptEvent(self.time, switch=target), *later]
            )
        except ValueError as exc:
            raise ValueError(f"order_switch({str(target)!r}) at t={self.time:g}: {exc}") from None
        self._ordered_formation = target
        self._pending_orders.append(target)
        self._deliver_orders()
        self._called_at()

    def _called_at(self) -> None:
        """An event given by a call (arrive_now, order_switch, member_departs): run on from it.

        The default horizon counts from it, so a call after long idle time is not cut short.
        """
        self._last_scripted = max(self._last_scripted, self.time)
        self.running = True

    def _deliver_orders(self) -> None:
        """Hand pending switch orders to the leader once there is one (not mid hand-over)."""
        if not self._pending_orders:
            return
        leader = self.leader_agent
        if leader.is_leader:
            leader.orders.extend(self._pending_orders)
            self._pending_orders.clear()
            self.controller.run_internal(leader)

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

    def note_motion(self, end: float) -> None:
        """A protocol action under way (a timed move, an applied wave) ends at this time."""
        self._motion_end = max(self._motion_end, end)

    # --- frame ----------------------------------------------------------------------------
    def frame_origin(self) -> np.ndarray:
        """The formation frame's origin now: it travels along the heading at fv."""
        hx, hy = self.heading
        return self._origin + self.formation_velocity * self.time * np.array([hx, hy])

    def frame_offset_of_world(self, point: np.ndarray) -> tuple[float, float]:
        """A world point as a frame offset in units of d."""
        rel = (np.asarray(point, dtype=float) - self.frame_origin()) / self.spacing
        rx, ry = right_vector(self.heading)
        hx, hy = self.heading
        return (float(rel[0] * rx + rel[1] * ry), float(rel[0] * hx + rel[1] * hy))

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
        if spatial is not None and self.running and self._protocol_idle() and spatial.stranded():
            self.running = False  # nothing will ever change again: the run ends here
        if self.quiescent():
            rested = self.time_to_rest
            self.running = False
            self.time_to_rest = max(
                self.network.last_delivery,
                self._last_script_time,
                self._motion_end,
                0.0 if self.spatial is None else self.spatial.motion_end,
            )
            if self._observed() != self._last_observed or self.time_to_rest != rested:
                self.datacollector.collect(self)  # the rest's row, once: not again every tick
                self._last_observed = self._observed()

    def idle_until(self) -> float:
        """The first time at which a tick could act with no event before it (inf if none).

        Between events only the ends of moves under way change what ``step()`` sees.
        """
        now = self._time  # (what model.time reads, without its descriptor: once per tick)
        wake = self._motion_end if self._motion_end > now else math.inf
        if self.spatial is not None and now < self.spatial.motion_end < wake:
            wake = self.spatial.motion_end
        return wake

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
        return self._protocol_idle() and (self.spatial is None or self.spatial.idle())

    def _protocol_idle(self) -> bool:
        """Quiescent but for the spatial mode's searchers, detours and obstacles."""
        return (
            self.network.idle
            and not self._script
            and not self._waiting_arrivals
            and not self._pending_orders
            and self.time >= self._motion_end
            and not self.failures.busy
            and (self.waves is None or not self.waves.busy)
        )

    def unrest(self) -> str | None:
        """Why the model is not at rest, in one line; None when it is."""
        if self.at_rest():
            return None
        spatial = None if self.spatial is None else self.spatial.unrest()
        if spatial is not None and spatial.startswith(("out_of_range", "blocked_slot")):
            return spatial  # (the outcomes that no amount of time resolves come first)
        if not self.network.idle:
            return "messages in flight"
        if self._script or self._waiting_arrivals:
            return "scripted events still to come"
        if self._pending_orders:
            return "switch orders waiting for a leader"
        if self.failures.busy:
            return "a failure or leave waiting for the next rest, or its heal under way"
        if self.time < self._motion_end or (self.waves is not None and self.waves.busy):
            return f"moves under way until t={self._motion_end:g}"
        if spatial is not None:
            return spatial
        stuck = sorted(a.unique_id for a in self.stalled_agents())
        return f"agents {stuck} still waiting on the protocol"

    def stalled_agents(self) -> list[FormationAgent]:
        """Agents still keeping mail or waiting on something (none once at rest)."""
        gone = self.failures.gone
        return [
            a
            for a in self.agents
            if a.unique_id not in gone
            and (
                a.deferred
                or a.held
                or a.switching
                or a.orders
                or a.busy_with is not None
                or a.pending_side is not None
                or a.SF is Status.FREE
            )
        ]

    def at_rest(self) -> bool:
        """Quiescent and no agent waiting on anything."""
        return self.quiescent() and not self.stalled_agents()

    def default_max_time(self) -> float:
        """A generous horizon: the last scripted event plus many formation-wide waves."""
        # In spatial mode the heals follow timeouts, which may recur without end (a slot in an
        # obstacle of a formation that stands): they do not move the horizon.
        done = self._last_scripted
        if self.spatial is None:
            done = max(done, self._last_script_time)
        last = max(done, self._script[-1].t if self._script else 0.0)
        n = self.n_arrivals + 1
        horizon = last + 200.0 * self.latency * (n + 10) + self._motion_end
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
        return self.spatial is not None and bool(self.spatial.stranded()) and self._protocol_idle()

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
        if not snap["at_rest"]:  # why not, in one line (docs/protocol.md section 8)
            snap["not_at_rest"] = self.unrest()
        if self.spatial is not None and self.spatial.p.obstacles:
            snap["obstacles"] = [o.to_json() for o in self.spatial.p.obstacles]
        return snap
