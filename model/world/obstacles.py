"""Obstacles of the spatial mode: circles and rectangles, their signed distance and normals."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

SHAPES = ("circle", "rect")
SEGMENT_SAMPLES = 24  # at least this many points tested along a straight leg


@dataclass(frozen=True)
class Obstacle:
    """A circle (x, y, r) or an axis-aligned rectangle (x0, y0, x1, y1), in world units."""

    kind: str
    values: tuple[float, ...]

    def distance(self, p: np.ndarray) -> float:
        """Signed distance from a point to the boundary (negative inside)."""
        if self.kind == "circle":
            x, y, r = self.values
            return math.hypot(p[0] - x, p[1] - y) - r
        x0, y0, x1, y1 = self.values
        cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
        qx, qy = abs(p[0] - cx) - hx, abs(p[1] - cy) - hy
        outside = math.hypot(max(qx, 0.0), max(qy, 0.0))
        return outside + min(max(qx, qy), 0.0)

    def bounding_circle(self) -> tuple[float, float, float]:
        """(x, y, r) of a circle holding the obstacle: no point is nearer it than to the circle."""
        if self.kind == "circle":
            x, y, r = self.values
            return (x, y, r)
        x0, y0, x1, y1 = self.values
        return ((x0 + x1) / 2, (y0 + y1) / 2, math.hypot((x1 - x0) / 2, (y1 - y0) / 2))

    def normal(self, p: np.ndarray) -> np.ndarray:
        """The outward unit normal of the boundary nearest to a point."""
        ex, ey = np.array([1e-6, 0.0]), np.array([0.0, 1e-6])
        gx = self.distance(p + ex) - self.distance(p - ex)
        gy = self.distance(p + ey) - self.distance(p - ey)
        g = np.array([gx, gy])
        norm = float(np.hypot(*g))
        return g / norm if norm > 0 else np.array([1.0, 0.0])

    def extent(self, axis: tuple[float, float]) -> tuple[float, float]:
        """The smallest and largest projection of the obstacle on a unit axis."""
        ax, ay = axis
        if self.kind == "circle":
            x, y, r = self.values
            c = x * ax + y * ay
            return (c - r, c + r)
        x0, y0, x1, y1 = self.values
        proj = [x * ax + y * ay for x in (x0, x1) for y in (y0, y1)]
        return (min(proj), max(proj))

    def to_json(self) -> dict[str, list[float]]:
        """The scenario form, {"circle": [x, y, r]} or {"rect": [x0, y0, x1, y1]}."""
        return {self.kind: list(self.values)}


def parse_obstacles(value: Any, where: str = "obstacles") -> tuple[Obstacle, ...]:
    """Obstacles from a list of {"circle": [x, y, r]} / {"rect": [x0, y0, x1, y1]}."""
    if isinstance(value, str) or not isinstance(value, Sequence):
        raise ValueError(f"{where} {value!r}: expected a list of circle / rect objects")
    out = []
    for i, item in enumerate(value):
        here = f"{where}[{i}]"
        if isinstance(item, Obstacle):
            out.append(item)
            continue
        if not isinstance(item, Mapping) or len(item) != 1 or next(iter(item)) not in SHAPES:
            raise ValueError(
                f'{here} {item!r}: expected {{"circle": [x, y, r]}} or {{"rect": [x0, y0, x1, y1]}}'
            )
        kind, numbers = next(iter(item.items()))
        size = 3 if kind == "circle" else 4
        ok = (
            isinstance(numbers, Sequence)
            and not isinstance(numbers, str)
            and len(numbers) == size
            and all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in numbers
            )
        )
        if not ok:
            raise ValueError(f"{here}.{kind} {numbers!r}: expected {size} finite numbers")
        vals = tuple(float(v) for v in numbers)
        if kind == "circle" and vals[2] <= 0:
            raise ValueError(f"{here}.circle radius {numbers[2]!r}: expected a number > 0")
        if kind == "rect" and (vals[2] <= vals[0] or vals[3] <= vals[1]):
            raise ValueError(f"{here}.rect {list(numbers)!r}: expected x0 < x1 and y0 < y1")
        out.append(Obstacle(kind, vals))
    return tuple(out)


def clearance(obstacles: Sequence[Obstacle], p: np.ndarray) -> float:
    """The signed distance from a point to the nearest obstacle (inf without obstacles)."""
    return min((o.distance(p) for o in obstacles), default=math.inf)


def nearest(obstacles: Sequence[Obstacle], p: np.ndarray) -> Obstacle | None:
    """The obstacle whose boundary is nearest to a point."""
    return min(obstacles, key=lambda o: o.distance(p), default=None)


def segment_clear(
    obstacles: Sequence[Obstacle], a: np.ndarray, b: np.ndarray, margin: float
) -> bool:
    """True if every sampled point of the segment a-b keeps the margin from every obstacle."""
    if not obstacles:
        return True
    samples = max(SEGMENT_SAMPLES, math.ceil(float(np.hypot(*(b - a))) / max(margin, 1e-9)))
    for k in range(1, samples + 1):
        p = a + (b - a) * (k / samples)
        if clearance(obstacles, p) < margin:
            return False
    return True
