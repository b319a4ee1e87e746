"""The wave engine's array store: the chain in a buffer, and offsets and counts kept lazily.

Offsets that a wave changes for a whole side, and the messages each member received, live in
numpy arrays while the engine owns them: per agent a base value, plus accumulators for every
member (``y_all``, ``r_all``) and for each side (``y_side``, ``r_side``); a side's wave moves
its chain index relative to ``idx0``. ``release`` writes the actual values back into the agents.
"""

from __future__ import annotations

from collections.abc import MutableMapping
from typing import TYPE_CHECKING

import numpy as np

from model.protocol.state import Formation

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent


class ChainStore:
    """The chain, left end to right end, and each member's lazy offset and received count."""

    def __init__(self) -> None:
        self.owns = False  # offsets and received counts live here, not in the agents
        # the chain in a buffer that grows at both ends: lo..hi, the leader at c
        self.chain = np.zeros(0, dtype=np.int32)
        self.lo = self.hi = self.c = 0
        # per agent (indexed by unique_id): lazy offsets and received counts; an agent's chain
        # index is found in the chain when needed, so a shift of the chain touches nothing else
        self.idx0 = np.zeros(0, dtype=np.int64)
        self.side = np.zeros(0, dtype=np.int64)
        self.x0 = np.zeros(0)
        self.y0 = np.zeros(0)
        self.r0 = np.zeros(0, dtype=np.int64)
        self.agent_at: list[FormationAgent | None] = []
        self.y_all = 0.0
        self.y_side = [0.0, 0.0, 0.0]  # left, leader, right
        self.r_all = 0
        self.r_side = [0, 0, 0]
        self.formation = Formation.WEDGE
        self.loads = 0  # times the arrays were filled from the agents (once per quiet stretch)

    def load(self, leader: FormationAgent, room: int) -> None:
        """Take the formation at rest from the agents into the arrays (room: spare slots a side)."""
        lefts, rights = [], []
        a = leader.left_n
        while a is not None:
            lefts.append(a)
            a = a.left_n
        a = leader.right_n
        while a is not None:
            rights.append(a)
            a = a.right_n
        members = [*reversed(lefts), leader, *rights]
        cap = len(members) + 2 * room
        self.chain = np.zeros(cap, dtype=np.int32)
        self.lo = room
        self.hi = room + len(members)
        self.c = room + len(lefts)
        uids = [m.unique_id for m in members]
        self.grow(max(uids))
        self.chain[self.lo : self.hi] = uids
        idx = np.asarray(uids)
        self.idx0[idx] = np.arange(self.lo, self.hi)
        self.side[idx] = [-1] * len(lefts) + [0] + [1] * len(rights)
        self.x0[idx] = [m.stored_offset[0] for m in members]
        self.y0[idx] = [m.stored_offset[1] for m in members]
        self.r0[idx] = 0
        for m in members:
            self.agent_at[m.unique_id] = m
        self.y_all, self.y_side = 0.0, [0.0, 0.0, 0.0]
        self.r_all, self.r_side = 0, [0, 0, 0]
        self.formation = leader.F
        self.owns = True
        self.loads += 1

    def release(self, received: MutableMapping[int, int]) -> None:
        """Write the lazy offsets back into the agents and add the counts to ``received``."""
        if not self.owns:
            return
        self.owns = False
        uids = self.chain[self.lo : self.hi]
        x, y, r = self.actual(uids, np.arange(self.lo, self.hi))
        agent_at = self.agent_at
        for uid, xx, yy in zip(uids.tolist(), x.tolist(), y.tolist(), strict=True):
            agent_at[uid].stored_offset = [xx, yy]
        for uid, rr in zip(uids.tolist(), r.tolist(), strict=True):
            if rr:
                received[uid] += rr

    def actual(self, uids: np.ndarray, index: np.ndarray) -> tuple:
        """Offsets x, y and messages received since the load, for agents at chain indexes."""
        side = self.side[uids]
        k = (index - self.idx0[uids]) * side
        f = self.formation
        dx = 0 if f is Formation.COLUMN else side * k
        dy = 0 if f is Formation.LINE else -k
        y_side = np.asarray(self.y_side)[side + 1]
        r_side = np.asarray(self.r_side)[side + 1]
        x = self.x0[uids] + dx
        y = self.y0[uids] + self.y_all + y_side + dy
        r = self.r0[uids] + self.r_all + r_side
        return x, y, r

    def one(self, uid: int, index: int) -> tuple[float, float, int]:
        """``actual`` for one agent, in plain Python numbers."""
        side = int(self.side[uid])
        k = (index - int(self.idx0[uid])) * side
        f = self.formation
        dx = 0 if f is Formation.COLUMN else side * k
        dy = 0 if f is Formation.LINE else -k
        x = float(self.x0[uid]) + dx
        y = float(self.y0[uid]) + self.y_all + self.y_side[side + 1] + dy
        r = int(self.r0[uid]) + self.r_all + self.r_side[side + 1]
        return x, y, r

    def set(self, uid: int, index: int, side: int, x: float, y: float, r: int) -> None:
        """Give an agent actual values on a side (the lazy bases absorb the accumulators)."""
        self.side[uid] = side
        self.idx0[uid] = index
        self.x0[uid] = x
        self.y0[uid] = y - self.y_all - self.y_side[side + 1]
        self.r0[uid] = r - self.r_all - self.r_side[side + 1]

    def move_side(self, uid: int, index: int, side: int) -> None:
        """An agent changes side (or becomes the leader, side 0) keeping its actual values."""
        x, y, r = self.one(uid, index)
        self.set(uid, index, side, x, y, r)

    def index(self, agent: FormationAgent) -> int:
        """The chain index of a member (a search: indexes shift with every insertion)."""
        hits = np.flatnonzero(self.chain[self.lo : self.hi] == agent.unique_id)
        return self.lo + int(hits[0]) if len(hits) else -1

    def grow(self, uid: int) -> None:
        """Make room in the per-agent arrays for this unique_id."""
        size = len(self.idx0)
        if uid < size:
            return
        new = max(2 * size, uid + 1, 64)
        for name in ("idx0", "side", "x0", "y0", "r0"):
            old = getattr(self, name)
            grown = np.zeros(new, dtype=old.dtype)
            grown[:size] = old
            setattr(self, name, grown)
        self.agent_at.extend([None] * (new - size))

    def ensure_room(self) -> int:
        """Recentre the chain in a larger buffer when an end is reached; the index shift."""
        if self.lo > 0 and self.hi < len(self.chain):
            return 0
        n = self.hi - self.lo
        cap = 2 * len(self.chain) + 8
        start = (cap - n) // 2
        shift = start - self.lo
        chain = np.zeros(cap, dtype=np.int32)
        chain[start : start + n] = self.chain[self.lo : self.hi]
        self.idx0[chain[start : start + n]] += shift
        self.chain, self.lo, self.hi, self.c = chain, start, start + n, self.c + shift
        return shift

    def at(self, index: int) -> FormationAgent | None:
        """The member at a chain index (None outside the chain)."""
        if self.lo <= index < self.hi:
            return self.agent_at[int(self.chain[index])]
        return None
