"""Reading a snapshot's chain: each member's side and index, its slot and its distance from it."""

from __future__ import annotations

import math
from typing import Any

from model.world.formation import Formation
from model.world.geometry import ideal_slot, right_vector, unit_heading


def chain_positions(snapshot: dict[str, Any]) -> dict[int, tuple[str, int]]:
    """(side, index) of every member reachable from the leader through the links."""
    agents = {a["id"]: a for a in snapshot["agents"]}
    leaders = [a["id"] for a in snapshot["agents"] if a["role"] == "leader"]
    if len(leaders) != 1:
        return {}
    lead = leaders[0]
    places: dict[int, tuple[str, int]] = {lead: ("leader", 0)}
    for side in ("left", "right"):
        current, index = agents[lead][side], 0
        while current is not None and current in agents and current not in places:
            index += 1
            places[current] = (side, index)
            current = agents[current][side]
    return places


def frame_offsets(snapshot: dict[str, Any]) -> dict[int, tuple[float, float]]:
    """Each member's (x, y) relative to the leader in the formation frame, in units of d."""
    leaders = [a for a in snapshot["agents"] if a["role"] == "leader"]
    if len(leaders) != 1:
        return {}
    hx, hy = unit_heading(snapshot["heading"])
    rx, ry = right_vector((hx, hy))
    lx, ly = leaders[0]["pos"]
    d = snapshot["spacing"]
    out = {}
    for a in snapshot["agents"]:
        if a["role"] == "free":
            continue
        dx, dy = (a["pos"][0] - lx) / d, (a["pos"][1] - ly) / d
        out[a["id"]] = (dx * rx + dy * ry, dx * hx + dy * hy)
    return out


def slot_errors(snapshot: dict[str, Any]) -> dict[int, float | None]:
    """Distance of each member from its ideal slot, in units of d (None if off the chain)."""
    formation = Formation(snapshot["formation"])
    places = chain_positions(snapshot)
    offsets = frame_offsets(snapshot)
    errors: dict[int, float | None] = {}
    for ident, (x, y) in offsets.items():
        place = places.get(ident)
        if place is None:
            errors[ident] = None
            continue
        side, index = place
        sx, sy = ideal_slot(formation, side, index)
        errors[ident] = math.hypot(x - sx, y - sy)
    return errors
