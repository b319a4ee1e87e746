"""The one agent class: the thesis's state variables, its neighbour addresses, its motion."""

from __future__ import annotations

import math
from collections import Counter, deque
from typing import TYPE_CHECKING, Any

import numpy as np
from mesa.experimental.continuous_space import ContinuousSpaceAgent

from model.protocol.state import (
    Alignment,
    Balance,
    Formation,
    NeighbourRole,
    PublicRole,
    Role,
    Status,
)
from model.world.geometry import to_world

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.messages import Message

LEFT, RIGHT = "left", "right"


class FormationAgent(ContinuousSpaceAgent):
    """An identical agent: no id or group size enters its decisions, only its state and mail.

    State variables (section 3.3.1): ``F`` formation, ``R`` role, ``SF`` status of formation,
    ``A`` alignment, ``RN`` role of the neighbour ahead, ``B`` balance; plus the addresses
    ``left_n`` / ``right_n`` (LeftN / RightN) and the shared ``heading``.
    """

    model: FormationModel

    def __init__(self, model: FormationModel, world_pos: np.ndarray) -> None:
        super().__init__(model.space, model)
        self.F = model.formation
        self.R = Role.LEADER
        self.SF = Status.FREE
        self.A = Alignment.RIGHT
        self.RN = NeighbourRole.LEADER
        self.B = Balance.BALANCED
        self.left_n: FormationAgent | None = None
        self.right_n: FormationAgent | None = None
        self.heading = model.heading
        # The leader's join counters since the last reset (section 3.2.1).
        self.left_count = 0
        self.right_count = 0
        # Added state for concurrency control (docs/protocol.md).
        self.busy_with: FormationAgent | None = None
        self.held = False
        self.switching = False
        self.awaiting: Counter[str] = Counter()  # Held answers still due, per side
        self.orders: deque[Formation] = deque()
        self.switch_target: Formation | None = None
        self.switch_cause: tuple[str, int] = ("switch", -1)
        self.deferred: list[Message] = []
        self.pending_side: str | None = None
        self.pending_sends: list[Message] = []
        self.last_counted_join = -1
        self.census: dict[str, int | None] = {}  # a new leader's side counts still due (heal)
        # Faults at any moment (docs/protocol.md section 11).
        self.meeting: FormationAgent | None = None  # a newcomer: the member it met
        self.awaits: FormationAgent | None = None  # the member whose Close or Crown it awaits
        self.link_from: FormationAgent | None = None  # pending: where its Link comes from
        self.lost_to: set[int] = set()  # ids its mail never reached (their beacons said so)
        self.dead: set[int] = set()  # ids it took for failed: their late mail is dropped
        self.epoch = 0  # the last leader census seen: joins before it are counted by it
        self.idle = False  # dissolved: free, dropping all mail, waiting to meet the formation
        # Where the agent is: a frame offset once in formation, a world point while free.
        self.offset: list[float] | None = None
        self.world_pos = np.asarray(world_pos, dtype=float)
        self.motion_from: tuple[float, float] = (0.0, 0.0)
        self.motion_start = 0.0
        self.motion_end = 0.0
        self.join_index = -1
        self.arrival_time = 0.0
        self.met: tuple[str, int] = ("unknown", -1)  # side and index of the member it met
        self.detour: Any = None  # spatial mode: an obstacle detour under way (model.spatial)
        self.position = self.world_pos

    # --- roles and sides -------------------------------------------------------------
    @property
    def public_role(self) -> PublicRole:
        """free, leader, left_follower or right_follower."""
        if self.SF is Status.FREE:
            return PublicRole.FREE
        if self.R is Role.LEADER:
            return PublicRole.LEADER
        return PublicRole.LEFT_FOLLOWER if self.A is Alignment.LEFT else PublicRole.RIGHT_FOLLOWER

    @property
    def is_leader(self) -> bool:
        """True for an in-formation agent with R = leader."""
        return self.SF is Status.IN_FORMATION and self.R is Role.LEADER

    @property
    def inward_side(self) -> str | None:
        """The side of the neighbour towards the leader (None for the leader)."""
        if self.R is Role.LEADER:
            return None
        return LEFT if self.A is Alignment.RIGHT else RIGHT

    @property
    def outward_side(self) -> str | None:
        """The side away from the leader (None for the leader, which has two)."""
        if self.R is Role.LEADER:
            return None
        return RIGHT if self.A is Alignment.RIGHT else LEFT

    @property
    def join_side(self) -> str:
        """Where a newcomer meeting this member goes: right of the leader and right followers."""
        return LEFT if (self.R is Role.FOLLOWER and self.A is Alignment.LEFT) else RIGHT

    def neighbour(self, side: str | None) -> FormationAgent | None:
        """LeftN or RightN."""
        if side == LEFT:
            return self.left_n
        if side == RIGHT:
            return self.right_n
        return None

    def set_neighbour(self, side: str, agent: FormationAgent | None) -> None:
        """Store an address as LeftN or RightN."""
        if side == LEFT:
            self.left_n = agent
        else:
            self.right_n = agent

    def side_of(self, agent: FormationAgent | None) -> str | None:
        """Which neighbour slot holds this agent, if any."""
        if agent is None:
            return None
        if agent is self.left_n:
            return LEFT
        if agent is self.right_n:
            return RIGHT
        return None

    @property
    def ready(self) -> bool:
        """In formation and not waiting on a split or a relink."""
        return (
            self.SF is Status.IN_FORMATION
            and self.busy_with is None
            and self.pending_side is None
            and not self.census  # a new leader counts its sides before it balances (x25)
        )

    @property
    def steady(self) -> bool:
        """In formation and in no operation: nothing deferred, held, awaited or half done."""
        return (
            self.SF is Status.IN_FORMATION
            and self.busy_with is None
            and self.pending_side is None
            and not self.held
            and not self.switching
            and not self.deferred
            and not self.census
            and not any(v > 0 for v in self.awaiting.values())
        )

    @property
    def waiting(self) -> bool:
        """Waiting on the protocol: deferred mail, a hold, a switch, orders, a split or relink,
        or not yet placed (a newcomer); no agent is, at rest (docs/protocol.md section 8)."""
        return bool(
            self.deferred
            or self.held
            or self.switching
            or self.orders
            or self.busy_with is not None
            or self.pending_side is not None
            or self.awaits is not None
            or self.SF is Status.FREE
        )

    # --- motion ----------------------------------------------------------------------
    def place(self, offset: tuple[float, float]) -> None:
        """Take a slot: the first offset of a newcomer (it moves there from where it was)."""
        model = self.model
        start = model.frame.offset_of_world(self.world_pos)
        self.offset = [float(offset[0]), float(offset[1])]
        self._start_motion(start)

    def move_by(self, dx: float, dy: float) -> None:
        """Move by (dx, dy) in the formation frame, in units of d."""
        if dx == 0 and dy == 0:
            return
        if self.model.motion_meter is not None:  # (issue 31: every method's moves, one meter)
            self.model.motion_meter(self, dx, dy)
        timed = self.model.timed_moves  # (without timed moves there is no motion to start)
        start = self.shown_offset(self.model.time) if timed else None
        offset = self.offset
        offset[0] += dx
        offset[1] += dy
        if timed:
            self._start_motion(start)

    def _start_motion(self, start: tuple[float, float]) -> None:
        model = self.model
        if not model.timed_moves:
            return
        dist = math.hypot(self.offset[0] - start[0], self.offset[1] - start[1]) * model.spacing
        self.motion_from = start
        self.motion_start = model.time
        self.motion_end = model.time + dist / model.formation_velocity
        model.rest.note_motion(self.motion_end)

    def shown_offset(self, time: float) -> tuple[float, float]:
        """Where the agent physically is, in the frame, at a time (lags the slot in timed mode)."""
        x, y = self.offset
        if time >= self.motion_end or self.motion_end <= self.motion_start:
            return (x, y)
        frac = (time - self.motion_start) / (self.motion_end - self.motion_start)
        fx, fy = self.motion_from
        return (fx + (x - fx) * frac, fy + (y - fy) * frac)

    def sync_position(self) -> None:
        """Write the current world position into the Mesa continuous space."""
        model = self.model
        if self.offset is not None and self.detour is None:
            self.world_pos = to_world(
                self.shown_offset(model.time), model.frame.origin(), self.heading, model.spacing
            )
        self.position = self.world_pos
