"""Spatial mode: free agents climb the members' HELLO beacons; members detour round obstacles.

Sections 4.1 / 4.2.2 (search) and 3.4 (obstacles, recovery) of the thesis; the rules and
their costs are in docs/protocol.md section 10. Everything moves on one recurring Mesa event
every ``MOTION_DT``; beacons are sampled every ``beacon_period``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from mesa.time import Schedule

from model.engine.clock import check_clock
from model.modes.script import check_number
from model.modes.search import (
    LOST_RULES,
    WALK_TURN,
    Searcher,
    Steps,
    contacts,
    nearest_within,
    points_of,
    tree,
)
from model.protocol.state import Role, Status
from model.world.geometry import right_vector, to_world
from model.world.obstacles import Obstacle, clearance, nearest, parse_obstacles, segment_clear

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.agents import FormationAgent

MODES = ("scripted", "spatial")
#: What a wedge balance does to where the formation is: the thesis's rule moves the heavy side
#: forward two slots and so the leader's slot one forward and one sideways at every balance;
#: "anchored" shifts the frame back after it, so the leader stays on the meeting point's track.
DRIFT_RULES = ("thesis", "anchored")
MOTION_DT = 0.25  # the motion tick: free and detouring agents move every dt time units
TURN_LOG = math.radians(5.0)  # section 3.4: a heading change beyond 5 degrees starts a new leg
CLEARANCE = 0.25  # distance kept from obstacles, in units of d
TIE = 0.05  # when neither way round gets this much closer, the side is drawn at random
SPAWN_TRIES = 1000
#: The defaults of the thesis's scenario (11 agents); beyond 11 agents both grow as √(n/11),
#: which keeps the free agents' density and the range-to-workspace ratio of that scenario.
THESIS_AGENTS, THESIS_WORKSPACE, THESIS_BEACON_RANGE = 11, 20.0, 30.0


def scale(n_agents: int | None) -> float:
    """How much the default workspace and beacon range grow for n agents: max(1, √(n/11))."""
    if not isinstance(n_agents, int) or n_agents <= THESIS_AGENTS:
        return 1.0  # (None: events give the agents; a bad count is refused later, in one line)
    return math.sqrt(n_agents / THESIS_AGENTS)


@dataclass(frozen=True)
class SpatialParams:
    """The spatial mode's keywords, validated."""

    searching_velocity: float
    beacon_period: float
    beacon_range: float
    workspace: float
    contact_range: float
    obstacles: tuple[Obstacle, ...]
    recovery_timeout: float
    lost: str = "stay"
    drift: str = "thesis"


def check_spatial(
    mode: str,
    searching_velocity: float,
    beacon_period: float,
    beacon_range: float | None,
    workspace: float | None,
    contact_range: float,
    obstacles: Sequence[Any],
    recovery_timeout: float,
    formation_velocity: float,
    n_agents: int | None = None,
    lost: str = "stay",
    drift: str | None = None,
) -> SpatialParams:
    """Validate the spatial keywords (also in scripted mode, where they are unused).

    ``beacon_period`` comes already checked (``model.failures.check_beacons``); a
    ``beacon_range`` or ``workspace`` of None takes its default for ``n_agents`` (``scale``),
    a ``drift`` of None the thesis's rule up to 11 agents and "anchored" beyond.
    """
    if mode not in MODES:
        raise ValueError(f"mode {mode!r}: expected one of {', '.join(MODES)}")
    check_number(searching_velocity, "searching_velocity", strict=True)
    if mode == "spatial" and searching_velocity <= formation_velocity:
        raise ValueError(
            f"searching_velocity {searching_velocity!r}: expected a number > "
            f"formation_velocity {formation_velocity!r} (section 4.1)"
        )
    grow = scale(n_agents)
    beacon_range = THESIS_BEACON_RANGE * grow if beacon_range is None else beacon_range
    workspace = THESIS_WORKSPACE * grow if workspace is None else workspace
    if drift is None:
        drift = "thesis" if scale(n_agents) == 1.0 else "anchored"
    check_number(beacon_range, "beacon_range", strict=True)
    check_number(workspace, "workspace", strict=True)
    check_number(contact_range, "contact_range", strict=True)
    check_clock(check_number(recovery_timeout, "recovery_timeout", strict=True), "recovery_timeout")
    for name, value, allowed in (("lost", lost, LOST_RULES), ("drift", drift, DRIFT_RULES)):
        if value not in allowed:
            raise ValueError(f"{name} {value!r}: expected one of {', '.join(allowed)}")
    return SpatialParams(
        float(searching_velocity),
        float(beacon_period),
        float(beacon_range),
        float(workspace),
        float(contact_range),
        parse_obstacles(obstacles),
        float(recovery_timeout),
        lost,
        drift,
    )


def recovery_vector(
    fv: float,
    alpha: float,
    ti: float,
    legs: Sequence[tuple[float, float, float]],
    shift: Sequence[float] = (0.0, 0.0),
) -> tuple[float, float, float, float]:
    """Section 3.4: mv = ov - tv, its length and angle (atan2), from the logged legs (β, v, c).

    ``shift`` adds the world displacement the protocol gave the agent's slot meanwhile.
    """
    ov_x = fv * ti * math.cos(alpha) + shift[0]
    ov_y = fv * ti * math.sin(alpha) + shift[1]
    tv_x = sum(v * c * math.cos(beta) for beta, v, c in legs)
    tv_y = sum(v * c * math.sin(beta) for beta, v, c in legs)
    mv_x, mv_y = ov_x - tv_x, ov_y - tv_y
    return (mv_x, mv_y, math.hypot(mv_x, mv_y), math.atan2(mv_y, mv_x))


@dataclass
class Detour:
    """A member's obstacle episode (section 3.4): what it stored, the legs it logged."""

    start: float
    alpha: float
    fv: float
    offset0: tuple[float, float]
    pos: np.ndarray
    legs: list[tuple[float, float, float]] = field(default_factory=list)
    leg: tuple[float, float] | None = None  # the open leg's (β, v)
    leg_start: float = 0.0
    phase: str = "avoid"
    turn: int = 0  # +1 / -1: the way round the obstacle while following its boundary
    theta: float = 0.0
    remaining: float = 0.0

    def logged(self, now: float) -> list[tuple[float, float, float]]:
        """The closed legs and the open one up to now."""
        if self.leg is None:
            return list(self.legs)
        return [*self.legs, (self.leg[0], self.leg[1], now - self.leg_start)]

    def log(self, now: float, beta: float, v: float) -> None:
        """Keep the open leg unless the heading turns past 5 degrees or the speed changes."""
        if self.leg is not None:
            turn = abs((beta - self.leg[0] + math.pi) % (2 * math.pi) - math.pi)
            if (turn <= TURN_LOG or v == 0.0) and v == self.leg[1]:
                return
            self.legs.append((self.leg[0], self.leg[1], now - self.leg_start))
        self.leg, self.leg_start = (beta, v), now


class Spatial:
    """The environment of the spatial mode: search, contact, beacons, detours, recovery."""

    def __init__(self, model: FormationModel, params: SpatialParams, n_free: int) -> None:
        self.model = model
        self.p = params
        self.margin = CLEARANCE * model.spacing
        # the obstacles' bounding circles, one row each, for the riders' coarse test (_ride)
        self._bounds = np.array([o.bounding_circle() for o in params.obstacles]).reshape(-1, 3)
        self.searchers: dict[FormationAgent, Searcher] = {}
        self.detouring: list[FormationAgent] = []
        self.departed_at: dict[FormationAgent, float] = {}
        self.episodes: list[dict[str, Any]] = []
        self.lost_to_timeout = 0
        self.rejoin_times: list[float] = []
        self.blocked_leavers: set[FormationAgent] = set()  # timed out of a standing formation
        self.motion_end = 0.0  # the searchers' and detours' clock, apart from the protocol's
        self._next_beacon = 0.0
        self.anchor = (0.0, 0.0)  # the leader's offset the frame was last anchored on
        self._check_meeting_point()
        for _ in range(n_free):
            self._spawn()
        self._ticker = model.schedule_recurring(
            self.tick, Schedule(interval=MOTION_DT, start=MOTION_DT)
        )

    def _check_meeting_point(self) -> None:
        """The initial leader starts at the meeting point: no obstacle may cover it."""
        for i, obstacle in enumerate(self.p.obstacles):
            if obstacle.distance(self.model.leader_agent.world_pos) < self.margin:
                raise ValueError(
                    f"obstacles[{i}] {obstacle.to_json()!r}: expected it at least "
                    f"{CLEARANCE:g} spacings clear of the meeting point (0, 0), where the "
                    "initial leader starts"
                )

    def _spawn(self) -> None:

        model, half = self.model, self.p.workspace / 2.0
        for _ in range(SPAWN_TRIES):
            spot = model.rng.uniform(-half, half, size=2)
            near_leader = math.hypot(*(spot - model.leader_agent.world_pos))
            if clearance(self.p.obstacles, spot) >= self.margin and (
                near_leader > self.p.contact_range
            ):
                break
        else:
            raise ValueError(
                f"workspace {self.p.workspace!r}: the obstacles leave no room to scatter agents"
            )
        agent = model.engine.agent_class(model, spot)
        self.searchers[agent] = Searcher(float(model.rng.uniform(0.0, 2.0 * math.pi)))

    # --- the state the model asks about ---------------------------------------------------
    def idle(self) -> bool:
        """No agent searching, no detour under way, no obstacle still ahead of the formation.

        With drift "anchored" the frame is first anchored on the leader (``_anchor``): the
        last balances may come after the last searcher joined, when no tick runs any more.
        """
        if self.p.drift == "anchored":
            self._anchor()
        return (
            not self.searchers
            and not self.detouring
            and self.model.time >= self.motion_end
            and not self._obstacles_ahead()
        )

    def _obstacles_ahead(self) -> bool:
        model = self.model
        if model.formation_velocity <= 0 or not self.p.obstacles or not model.members:
            return False
        h = model.heading
        rear = min(float(self._now_at(a) @ np.array(h)) for a in model.members)
        return any(o.extent(h)[1] + self.margin >= rear for o in self.p.obstacles)

    def _now_at(self, member: FormationAgent) -> np.ndarray:
        """Where a member is now: on its detour, or riding the frame (world_pos may be older)."""
        if member.detour is not None or member.offset is None:
            return member.world_pos
        model = self.model
        return to_world(
            member.shown_offset(model.time), model.frame.origin(), member.heading, model.spacing
        )

    def horizon(self) -> float:
        """A generous time by which every agent should have found the formation."""
        p, model = self.p, self.model
        search = (
            40.0
            * (p.workspace + p.beacon_range)
            / (p.searching_velocity - model.formation_velocity)
        )
        passing = 0.0
        if model.formation_velocity > 0 and p.obstacles:
            far = max(o.extent(model.heading)[1] for o in p.obstacles)
            passing = max(far, 0.0) / model.formation_velocity
        return search + passing + 4.0 * p.recovery_timeout

    def stranded(self) -> list[int]:
        """Searchers that can never hear a beacon again, once nothing else moves or is sent.

        Section 4.2.2: a free agent that hears no HELLO does not move. If none hears one, no
        member is detouring, no obstacle lies ahead and the protocol is idle, the formation is
        rigid: standing still (fv = 0), or moving away from every searcher behind its rearmost
        member. Then nothing will change again; otherwise the list is empty.
        """
        model = self.model
        if not self.searchers or self.detouring or self._obstacles_ahead():
            return []
        if any(s.moving or not s.sampled for s in self.searchers.values()):
            return []
        if model.formation_velocity > 0:
            h = np.array(model.heading)
            rear = min(float(self._now_at(a) @ h) for a in model.members)
            if any(float(a.world_pos @ h) >= rear for a in self.searchers):
                return []
        return sorted(a.unique_id for a in self.searchers)

    def blocked(self) -> list[int]:
        """Agents kept from their slots by an obstacle while the formation stands (fv = 0).

        Members whose slot lies within an obstacle's clearance, and agents that left such a
        slot on their timeout and search still (with fv = 0 a detour ends unrecovered only there).
        """
        model = self.model
        if model.formation_velocity > 0 or not self.p.obstacles:
            return []
        held = {
            a.unique_id
            for a in model.members
            if a.SF is Status.IN_FORMATION
            and clearance(self.p.obstacles, self._slot_world(a)) < self.margin
        }
        return sorted(held | {a.unique_id for a in self.blocked_leavers if a in self.searchers})

    def unrest(self) -> str | None:
        """Why the spatial part keeps the run from rest, in one line (None: it does not)."""
        stranded = self.stranded()
        if stranded:
            return (
                f"out_of_range: agents {stranded} hear no beacon and, as section 4.2.2 says, "
                "stay where they are; the formation will not come within range again"
            )
        blocked = self.blocked()
        if blocked:
            return (
                f"blocked_slot: agents {blocked} hold, or left on their timeout, slots inside "
                "an obstacle's clearance, and the formation does not move "
                "(formation_velocity 0): such a slot cannot be held"
            )
        lost = sorted(a.unique_id for a, s in self.searchers.items() if not s.moving)
        if lost:
            return f"out_of_range: agents {lost} hear no beacon and stay where they are"
        if self.searchers:
            return f"searching: agents {sorted(a.unique_id for a in self.searchers)}"
        if self.detouring:
            return f"detouring: members {sorted(a.unique_id for a in self.detouring)}"
        if self._obstacles_ahead():
            return "obstacles still ahead of the formation's rearmost member"
        return None

    def metrics(self) -> dict[str, Any]:
        """avoidance_episodes, recovery_error_max, lost_to_timeout, rejoin_time, out_of_range."""
        errors = [e["recovery_error"] for e in self.episodes if e["recovered"]]
        return {
            "avoidance_episodes": len(self.episodes) + len(self.detouring),
            "recovery_error_max": max(errors) if errors else None,
            "lost_to_timeout": self.lost_to_timeout,
            "rejoin_time": max(self.rejoin_times) if self.rejoin_times else None,
            "out_of_range": sum(1 for s in self.searchers.values() if not s.hearing),
        }

    def note_join(self, agent: FormationAgent) -> None:
        """A join: if the agent had been lost to a timeout, how long it took to rejoin."""
        self.blocked_leavers.discard(agent)
        left = self.departed_at.pop(agent, None)
        if left is not None:
            self.rejoin_times.append(self.model.time - left)

    # --- the motion tick -------------------------------------------------------------------
    def tick(self) -> None:
        """One motion tick: beacons when due, free agents search, members ride or detour."""
        model = self.model
        if not self.searchers and not self.detouring and not self.p.obstacles:
            # Nothing will move below the protocol again (without obstacles no detour, and so no
            # timeout, can start): stop ticking, so idle time costs nothing.
            self._ticker.stop()
            return
        if self.p.drift == "anchored":
            self._anchor()
        self._sync()
        if self.searchers and model.time + 1e-9 >= self._next_beacon:
            self._beacon_round()
        while self._next_beacon <= model.time + 1e-9:
            self._next_beacon += self.p.beacon_period
        if self.searchers or self.detouring:  # (not the protocol's motion: no heal waits on it)
            self.motion_end = max(self.motion_end, model.time + MOTION_DT)
        self._search()
        if self.p.obstacles:
            self._ride()
        for agent in list(self.detouring):
            if model.failures.is_gone(agent) or agent.offset is None:
                # it failed or left while on its detour, or its piece dissolved (a free agent
                # now, with no slot to recover)
                self._end_detour(agent, recovered=False)
                continue
            self._detour_step(agent)

    def _member_points(self) -> tuple[list[FormationAgent], np.ndarray]:
        members = [a for a in self.model.members if a.SF is Status.IN_FORMATION]
        return members, points_of(members)

    def _beacon_round(self) -> None:
        """Every member sends HELLO; each free agent compares the strongest with the last."""
        model = self.model
        _, points = self._member_points()
        order = list(self.searchers)
        at = points_of(order)
        _, dist = nearest_within(tree(points), points, at, self.p.beacon_range)
        for agent, near in zip(order, dist.tolist(), strict=True):
            s = self.searchers[agent]
            s.sampled = True
            if near == math.inf:
                s.hearing, s.last = False, None  # section 4.2.2: no HELLO, no move
                if self.p.lost == "walk":  # (or it walks on, its course turning at random)
                    s.walking = True
                    s.course += float(model.rng.uniform(-WALK_TURN, WALK_TURN))
                continue
            s.walking = False
            strength = 1.0 / (1.0 + (near / model.spacing) ** 2)
            if s.last is not None and strength <= s.last:
                s.course += float(model.rng.uniform(0.5 * math.pi, 1.5 * math.pi))
            s.hearing, s.last = True, strength

    def _search(self) -> None:
        """Free agents hearing a beacon move at sv; obstacles and other free agents deflect."""
        step = self.p.searching_velocity * MOTION_DT
        steps = Steps(self.searchers, self.p.obstacles, self.margin, self.p.contact_range, step)
        self._place(steps.run())
        members, points = self._member_points()
        if not members or self.model.failures.healing:
            return
        order = list(self.searchers)
        at = points_of(order)
        for row, k in contacts(tree(points), points, at, self.p.contact_range):
            if self.model.failures.healing:
                break
            self._discover(order[row], members[k])

    def _anchor(self) -> None:
        """Drift "anchored": shift the frame so the leader's slot is the meeting point's track.

        Each balance moves the leader's slot in the frame; the whole frame moves back by as
        much, at the first tick with a leader in role and no member detouring (a detour's
        recovery vector knows only the frame's own motion), so no agent's offset changes.
        """
        model = self.model
        leader = model.leader_agent
        if self.detouring or leader.offset is None or leader.R is not Role.LEADER:
            return
        dx, dy = leader.offset[0] - self.anchor[0], leader.offset[1] - self.anchor[1]
        if dx == 0.0 and dy == 0.0:
            return
        model.frame.start = (
            model.frame.start - to_world((dx, dy), (0.0, 0.0), model.heading, 1.0) * model.spacing
        )
        self.anchor = (leader.offset[0], leader.offset[1])

    def drift(self) -> float:
        """How far the leader is from the meeting point's track (start + fv·t·heading), in d."""
        model = self.model
        track = model.formation_velocity * model.time * np.array(model.heading)
        return float(math.hypot(*(self._now_at(model.leader_agent) - track)) / model.spacing)

    def _place(self, agents: list[FormationAgent]) -> None:
        """Write these agents' world positions into Mesa's space, in one step."""
        if not agents:
            return
        self.model.space.place(agents, points_of(agents))

    def _sync(self) -> None:
        """Every agent on the frame to its current place (world and Mesa), in one vectorised
        step: what ``FormationModel.sync_positions`` does one agent at a time."""
        model = self.model
        riders = [a for a in model.agents if a.offset is not None and a.detour is None]
        if not riders:
            return
        for agent, pos in zip(riders, self._slots_now(riders), strict=True):
            agent.world_pos = pos
        self._place(riders)

    def _slots_now(self, riders: list[FormationAgent]) -> np.ndarray:
        """The riders' places on the frame now, one row each: ``to_world`` in one step."""
        model = self.model
        offsets = np.array([a.shown_offset(model.time) for a in riders])
        heads = np.array([a.heading for a in riders])
        x, y = offsets[:, 0], offsets[:, 1]
        hx, hy = heads[:, 0], heads[:, 1]
        origin, d = model.frame.origin(), model.spacing
        world = np.empty((len(riders), 2))
        world[:, 0] = origin[0] + d * (x * hy + y * hx)  # (to_world: r = (hy, -hx))
        world[:, 1] = origin[1] + d * (x * -hx + y * hy)
        return world

    def _discover(self, agent: FormationAgent, member: FormationAgent) -> None:
        """Contact: the free agent starts the Discovered-agent negotiation (row b)."""
        del self.searchers[agent]
        self.model.failures.rejoin(agent)
        self.model.discover(agent, member)

    # --- members and obstacles (section 3.4) ----------------------------------------------
    def settled_view(self, snap: dict[str, Any]) -> dict[str, Any]:
        """A snapshot as the protocol left it: detouring members on their slots, searchers out."""
        searching = {a.unique_id for a in self.searchers}
        slots = {a.unique_id: self._slot_world(a) for a in self.detouring}
        agents = [
            {**a, "pos": [float(v) for v in slots[a["id"]]]} if a["id"] in slots else a
            for a in snap["agents"]
            if a["id"] not in searching
        ]
        return {**snap, "agents": agents}

    def _slot_world(self, agent: FormationAgent, later: float = 0.0) -> np.ndarray:
        model = self.model
        origin = model.frame.origin() + model.formation_velocity * later * np.array(model.heading)
        return to_world(agent.shown_offset(model.time), origin, agent.heading, model.spacing)

    def _ride(self) -> None:
        """A member whose slot runs into an obstacle starts a detour."""
        obstacles = self.p.obstacles
        riders = [a for a in self.model.members if a.detour is None and a.SF is Status.IN_FORMATION]
        for agent in self._near_obstacles(riders):
            here = self._slot_world(agent)
            nxt = self._slot_world(agent, MOTION_DT)
            gap = clearance(obstacles, nxt)
            if gap < self.margin and gap <= clearance(obstacles, here):
                self._start_detour(agent, here)

    def _near_obstacles(self, riders: list[FormationAgent]) -> list[FormationAgent]:
        """The riders whose slot may come within the margin of an obstacle in this tick, in
        order: one vectorised test against the obstacles' bounding circles, with room to spare
        for the tick's motion, so every rider it leaves out is one the exact test refuses."""
        if not riders or not len(self._bounds):
            return []
        world = self._slots_now(riders)
        cx, cy, r = self._bounds[:, 0], self._bounds[:, 1], self._bounds[:, 2]
        gap = np.hypot(world[:, :1] - cx, world[:, 1:] - cy) - r
        room = self.margin + self.model.formation_velocity * MOTION_DT + 0.01 * self.model.spacing
        near = (gap < room).any(axis=1)
        return [a for a, yes in zip(riders, near, strict=True) if yes]

    def _start_detour(self, agent: FormationAgent, here: np.ndarray) -> None:
        model = self.model
        hx, hy = model.heading
        agent.detour = Detour(
            start=model.time,
            alpha=math.atan2(hy, hx),
            fv=model.formation_velocity,
            offset0=(agent.offset[0], agent.offset[1]),
            pos=here.copy(),
        )
        agent.world_pos = here.copy()
        self.detouring.append(agent)

    def _shift(self, agent: FormationAgent) -> np.ndarray:
        """The world displacement of the agent's slot by protocol moves since the detour began."""
        model, d = self.model, agent.detour
        dx, dy = agent.offset[0] - d.offset0[0], agent.offset[1] - d.offset0[1]
        rx, ry = right_vector(agent.heading)
        hx, hy = agent.heading
        return model.spacing * np.array([dx * rx + dy * hx, dx * ry + dy * hy])

    def _detour_step(self, agent: FormationAgent) -> None:
        """Avoid (bug-style boundary following towards the slot), then recover by mv."""
        model, d, obstacles = self.model, agent.detour, self.p.obstacles
        now, sv = model.time, self.p.searching_velocity
        mv_x, mv_y, length, theta = recovery_vector(
            d.fv, d.alpha, now - d.start, d.logged(now), self._shift(agent)
        )
        mv = np.array([mv_x, mv_y])
        if d.phase == "avoid":
            if now - d.start > self.p.recovery_timeout and self._may_time_out():
                self._time_out(agent)
                return
            # Past the timeout but unable to leave yet (the last member, a busy formation or
            # an open heal): it goes on testing for recovery, so the detour can end by itself.
            if d.leg is not None and segment_clear(obstacles, d.pos, d.pos + mv, self.margin):
                d.phase, d.theta, d.remaining = "recover", theta, length
        if d.phase == "recover":
            move = min(sv * MOTION_DT, d.remaining)
            u = np.array([math.cos(d.theta), math.sin(d.theta)])
            if segment_clear(obstacles, d.pos, d.pos + move * u, self.margin):
                self._go(agent, now, u, move)
                d.remaining -= move
                if d.remaining <= 1e-9:
                    self._finish(agent)
                return
            d.phase = "avoid"
        u = mv / length if length > 1e-12 else np.array([math.cos(d.alpha), math.sin(d.alpha)])
        move = min(sv * MOTION_DT, length)
        nxt = d.pos + move * u
        gap = clearance(obstacles, nxt)
        if gap < self.margin and gap < clearance(obstacles, d.pos):
            n = nearest(obstacles, d.pos).normal(d.pos)
            if clearance(obstacles, d.pos) < self.margin and n @ u < 0:
                u = n  # pushed onto the obstacle by a protocol move: step out first
            else:
                t = np.array([-n[1], n[0]])
                if d.turn == 0:  # the way round, kept while the boundary is followed
                    dot = float(t @ u)
                    if abs(dot) >= TIE:
                        d.turn = 1 if dot > 0 else -1
                    else:
                        d.turn = 1 if model.rng.random() < 0.5 else -1
                u = d.turn * t
            move = sv * MOTION_DT
        else:
            d.turn = 0
        self._go(agent, now, u, move)

    def _may_time_out(self) -> bool:
        """A member may leave on its timeout now: another remains, all is quiet, no heal open."""
        model = self.model
        return (
            len(model.members) > 1
            and model.rest.messages_quiet()
            and model.rest.nobody_waiting(model.members)  # (no wave to race the relink)
            and not model.failures.healing
        )

    def _go(self, agent: FormationAgent, now: float, u: np.ndarray, move: float) -> None:
        """Move a detouring agent and log the leg (heading β, speed v) as section 3.4 does."""
        d = agent.detour
        v = move / MOTION_DT
        beta = math.atan2(u[1], u[0]) if move > 0 else (d.leg[0] if d.leg else d.alpha)
        d.log(now, beta, v)
        d.pos = d.pos + move * u
        agent.world_pos = d.pos.copy()
        agent.position = agent.world_pos

    def _finish(self, agent: FormationAgent) -> None:
        """The recovery leg is done: measure the error, then align on the slot (section 4.2.1)."""
        model, d = self.model, agent.detour
        now = model.time + MOTION_DT  # the last leg ends at the end of this tick
        error = math.hypot(*(d.pos - self._slot_world(agent, MOTION_DT))) / model.spacing
        self._end_detour(agent, recovered=True, end=now, error=error)

    def _end_detour(
        self,
        agent: FormationAgent,
        recovered: bool,
        end: float | None = None,
        error: float | None = None,
    ) -> None:
        """Record the detour's episode and drop it; an unrecovered agent stays where it is."""
        model, d = self.model, agent.detour
        end = model.time if end is None else end
        self.episodes.append(
            {
                "agent": agent.unique_id,
                "start": d.start,
                "end": end,
                "legs": len(d.logged(end)),
                "log": d.logged(end),
                "recovered": recovered,
                "recovery_error": error,
            }
        )
        if not recovered:
            agent.world_pos = d.pos.copy()
            agent.position = agent.world_pos
        agent.detour = None
        self.detouring.remove(agent)

    def _time_out(self, agent: FormationAgent) -> None:
        """Past the timeout: the member leaves the chain and searches as a free agent."""
        model, d = self.model, agent.detour
        agent.world_pos = d.pos.copy()
        agent.position = agent.world_pos
        model.failures.leave_now(agent)  # the graceful leave of section 11: rows x20-x35
        self._end_detour(agent, recovered=False)
        self.lost_to_timeout += 1
        self.departed_at[agent] = model.time
        if model.formation_velocity <= 0:  # a standing slot that a detour cannot reach
            self.blocked_leavers.add(agent)
        course = float(model.rng.uniform(0.0, 2.0 * math.pi))
        self.searchers[agent] = Searcher(course)
