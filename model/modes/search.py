"""The free agents' search of section 4.2.2, through spatial indexes (scipy's cKDTree).

Every query a searcher makes (the strongest beacon in range, another free agent in its way,
a member within contact range) asks a k-d tree for its few candidates and then tests those
with the same arithmetic as a test of every pair would, in the same order: the results are
the same as that all-pairs test's, at O(log n) per searcher instead of O(n).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from model.world.obstacles import Obstacle, clearance, nearest

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent

#: What a free agent that hears no beacon does: section 4.2.2's "does not move", or a walk.
LOST_RULES = ("stay", "walk")
#: How far a walking agent's course turns, at most, at each beacon round it hears nothing.
WALK_TURN = 0.5 * math.pi
SLACK = 1e-9  # relative: a tree's radius a hair wider than the exact test it feeds


@dataclass
class Searcher:
    """A free agent's search: its course and the strength of the last beacon it heard."""

    course: float
    last: float | None = None
    hearing: bool = False
    sampled: bool = False  # a beacon round has told it whether it hears one
    walking: bool = False  # it hears nothing and walks on (lost rule "walk")

    @property
    def moving(self) -> bool:
        """It moves this tick: it hears a beacon, or walks on without one."""
        return self.hearing or self.walking


def points_of(agents: Sequence[FormationAgent]) -> np.ndarray:
    """The agents' world positions as one (n, 2) array (np.array over many small arrays is
    several times slower than joining them)."""
    if not agents:
        return np.empty((0, 2))
    return np.concatenate([a.world_pos for a in agents]).reshape(-1, 2)


def tree(points: np.ndarray) -> cKDTree | None:
    """A k-d tree over points (None for no points)."""
    return cKDTree(points) if len(points) else None


def nearest_within(
    index: cKDTree | None, points: np.ndarray, at: np.ndarray, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``at``: the index of the nearest point within reach (-1 if none) and
    its distance, exactly as ``np.hypot`` over every point gives it (inf if none)."""
    found = np.full(len(at), -1, dtype=np.int64)
    dist = np.full(len(at), math.inf)
    if index is None or not len(at):
        return found, dist
    _, k = index.query(at, k=1, distance_upper_bound=reach * (1 + SLACK) + SLACK)
    hit = k < len(points)
    found[hit] = k[hit]
    dist[hit] = np.hypot(*(points[k[hit]] - at[hit]).T)
    found[dist > reach] = -1
    dist[dist > reach] = math.inf
    return found, dist


def contacts(
    index: cKDTree | None, points: np.ndarray, at: np.ndarray, reach: float
) -> list[tuple[int, int]]:
    """(searcher row, member row) for each searcher within reach of a member: the nearest one,
    the first in member order on a tie, as ``np.argmin`` over every member picks it."""
    if index is None or not len(at):
        return []
    out = []
    for row, near in enumerate(index.query_ball_point(at, reach * (1 + SLACK) + SLACK)):
        if not near:
            continue
        near = sorted(near)
        dist = np.hypot(*(points[near] - at[row]).T)
        k = int(np.argmin(dist))
        if dist[k] <= reach:
            out.append((row, near[k]))
    return out


class Steps:
    """One motion tick of the free agents: each moving searcher steps, deflected by what
    blocks it (an obstacle, or another free agent closer than the contact range)."""

    def __init__(
        self,
        searchers: dict[FormationAgent, Searcher],
        obstacles: Sequence[Obstacle],
        margin: float,
        contact_range: float,
        step: float,
    ) -> None:
        self.order = list(searchers)
        self.searchers = searchers
        self.obstacles = obstacles
        self.margin = margin
        self.contact = contact_range
        self.step = step
        at = points_of(self.order)
        self.index = tree(at)
        # Nothing moves further than one step in a tick: a free agent that could block a step
        # from pos lies within contact + 2 steps of pos where the tree saw it.
        self.reach = contact_range + 2.0 * step

    def run(self) -> list[FormationAgent]:
        """Move every moving searcher, in order; return those that moved."""
        rows = [i for i, a in enumerate(self.order) if self.searchers[a].moving]
        if not rows:
            return []
        at = points_of([self.order[i] for i in rows])
        courses = [self.searchers[self.order[i]].course for i in rows]
        u = np.array([[math.cos(c), math.sin(c)] for c in courses])
        near = self.index.query_ball_point(at, self.reach)
        # A searcher with nobody within reach (the tree saw itself only) and no obstacle
        # about steps straight on; nobody else can test against it, so all move at once.
        free = np.array([len(n) == 1 for n in near]) & (not self.obstacles)
        nxt = at[free] + self.step * u[free]
        moved = []
        for k, row in enumerate(np.flatnonzero(free).tolist()):
            agent = self.order[rows[row]]
            agent.world_pos = nxt[k]
            moved.append(agent)
        for row in np.flatnonzero(~free).tolist():
            i = rows[row]
            if self.step_one(i, sorted(near[row]), u[row]):
                moved.append(self.order[i])
        return moved

    def step_one(self, me: int, near: list[int], u: np.ndarray) -> bool:
        """One searcher's step, deflected onto a tangent by what blocks it; False: it stays."""
        agent = self.order[me]
        s, pos = self.searchers[agent], agent.world_pos
        normal = self.block(me, near, pos, pos + self.step * u)
        if normal is not None:
            t = np.array([-normal[1], normal[0]])
            t = t if t @ u >= 0 else -t
            s.course = math.atan2(t[1], t[0])
            u = t
            if self.block(me, near, pos, pos + self.step * u) is not None:
                return False
        agent.world_pos = pos + self.step * u
        return True

    def block(
        self, me: int, near: list[int], pos: np.ndarray, nxt: np.ndarray
    ) -> np.ndarray | None:
        """The outward normal of what blocks a step from pos to nxt, or None if it is clear."""
        obstacles = self.obstacles
        gap = clearance(obstacles, nxt)
        if gap < self.margin and gap < clearance(obstacles, pos):
            return nearest(obstacles, pos).normal(pos)
        for j in near:
            if j == me:
                continue
            q = self.order[j].world_pos
            now, then = math.hypot(*(pos - q)), math.hypot(*(nxt - q))
            if then < self.contact and then < now:
                return (pos - q) / now if now > 0 else np.array([1.0, 0.0])
        return None
