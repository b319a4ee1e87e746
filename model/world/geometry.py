"""Formation frame and ideal slots (PROTOCOL-NOTES, "Frame and slots").

Offsets are in the formation frame, in units of the spacing d: x lateral (right positive),
y along the heading (forward positive).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from model.world.formation import Formation

#: Lengths (spacing) and speeds (formation_velocity) the world's floats hold: coordinates stay
#: within about 10^6 spacings of the frame origin, and they and their squares must stay finite,
#: normal floats.
SCALE_LIMIT = 1e100


def check_scale(value: float, where: str) -> float:
    """A spacing or speed no larger than 1e100 (and a positive one no smaller than 1e-100)."""
    if value > SCALE_LIMIT or 0 < value < 1 / SCALE_LIMIT:
        raise ValueError(
            f"{where} {value!r}: expected at most 1e+100 and, unless 0, at least 1e-100 "
            "(world coordinates and their squares must stay finite floats)"
        )
    return value


def unit_heading(heading: Sequence[float]) -> tuple[float, float]:
    """The heading h as a unit vector; ValueError for a zero or malformed vector."""
    shown = list(heading) if isinstance(heading, list | tuple) else heading
    if (
        not isinstance(heading, Sequence)
        or isinstance(heading, str)
        or len(heading) != 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in heading)
    ):
        raise ValueError(f"heading {shown!r}: expected two numbers [hx, hy]")
    hx, hy = (float(v) for v in heading)
    norm = math.hypot(hx, hy)
    if not math.isfinite(norm) or norm == 0.0:
        raise ValueError(f"heading {list(heading)!r}: expected a non-zero finite vector")
    return (hx / norm, hy / norm)


def right_vector(heading: tuple[float, float]) -> tuple[float, float]:
    """r: the heading turned -90 degrees."""
    hx, hy = heading
    return (hy, -hx)


def to_world(
    offset: Sequence[float], origin: Sequence[float], heading: tuple[float, float], spacing: float
) -> np.ndarray:
    """World coordinates of a frame offset."""
    rx, ry = right_vector(heading)
    hx, hy = heading
    x, y = offset
    return np.array(
        [origin[0] + spacing * (x * rx + y * hx), origin[1] + spacing * (x * ry + y * hy)]
    )


def ideal_slot(formation: Formation, side: str, index: int) -> tuple[float, float]:
    """Slot of the index-th member from the leader on one side (column: index behind the leader)."""
    if index == 0:
        return (0.0, 0.0)
    sign = 1.0 if side == "right" else -1.0
    if formation is Formation.LINE:
        return (sign * index, 0.0)
    if formation is Formation.WEDGE:
        return (sign * index, -float(index))
    return (0.0, -float(index))
