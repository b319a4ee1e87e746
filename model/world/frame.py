"""The formation frame: an origin that travels along the heading at fv, offsets in units of d."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from model.world.geometry import right_vector


class Frame:
    """Where the formation frame is at the model's time, and world points in it."""

    def __init__(
        self,
        clock: Callable[[], float],
        heading: tuple[float, float],
        spacing: float,
        velocity: float,
    ) -> None:
        self._clock = clock
        self.heading = heading
        self.spacing = spacing
        self.velocity = velocity
        self.start = np.zeros(2)  # the origin at t = 0

    def origin(self) -> np.ndarray:
        """The frame's origin now: it travels along the heading at fv."""
        hx, hy = self.heading
        return self.start + self.velocity * self._clock() * np.array([hx, hy])

    def offset_of_world(self, point: np.ndarray) -> tuple[float, float]:
        """A world point as a frame offset in units of d."""
        rel = (np.asarray(point, dtype=float) - self.origin()) / self.spacing
        rx, ry = right_vector(self.heading)
        hx, hy = self.heading
        return (float(rel[0] * rx + rel[1] * ry), float(rel[0] * hx + rel[1] * hy))
