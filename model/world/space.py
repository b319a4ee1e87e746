"""The model's continuous space: Mesa's, grown whenever an agent moves past its bounds.

Mesa's ``ContinuousSpace`` has fixed bounds and refuses a position outside them, but a moving
formation travels ``formation_velocity * t``: as far as the run lasts. This space starts at
±10^6 spacings around the meeting point and doubles its half-width whenever a finite point
falls outside, so no run is ever refused for the distance it covered.
"""

from __future__ import annotations

import math
from random import Random

import numpy as np
from mesa import Agent
from mesa.experimental.continuous_space import ContinuousSpace
from numpy.typing import ArrayLike

#: The space starts this many spacings from the meeting point in every direction.
INITIAL_REACH = 1e6


class FormationSpace(ContinuousSpace):
    """A square continuous space centred on the meeting point that grows to hold any agent."""

    def __init__(self, spacing: float, random: Random, n_agents: int) -> None:
        bound = INITIAL_REACH * spacing
        super().__init__([[-bound, bound], [-bound, bound]], random=random, n_agents=n_agents)

    def in_bounds(self, point: ArrayLike) -> bool:
        """True if the point is inside, after growing the space to hold a finite point."""
        if super().in_bounds(point):
            return True
        reach = float(np.max(np.abs(np.asarray(point, dtype=float))))
        if not math.isfinite(reach):
            return False  # (Mesa then refuses it: no finite space holds it)
        half = float(self.dimensions[0, 1])
        while half < reach:
            half *= 2.0
        self.dimensions = np.array([[-half, half], [-half, half]])
        self.size = self.dimensions[:, 1] - self.dimensions[:, 0]
        self.center = np.zeros(2)
        return True

    def place(self, agents: list[Agent], points: np.ndarray) -> None:
        """Put these agents at these points (one row each) in one vectorised step."""
        self.in_bounds(np.max(np.abs(points), axis=0))  # (grows the space to hold them all)
        self.agent_positions[[self._agent_to_index[a] for a in agents]] = points
