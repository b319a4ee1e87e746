"""The five at-rest invariants of PROTOCOL-NOTES, checked on a snapshot.

Distances are in units of the spacing d. A snapshot's world positions hold a member's slot only
to the resolution of floats at their magnitude, so the tolerance grows by that resolution
(in d): a formation far from the origin, or a tiny spacing, is not failed for rounding. A
position or distance that is not a finite number never passes.
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from model.world.shape import chain_positions, slot_errors

TOLERANCE = 1e-6
#: Rounding, in units of the largest coordinate, that computing a world position may add.
ROUNDING = 16 * sys.float_info.epsilon
#: Positions that resolve slots more coarsely than this (in d) cannot show the shape at all.
COARSEST = 0.01


def resolution(snapshot: dict[str, Any]) -> float:
    """How finely the snapshot's world positions can tell slots apart, in units of d."""
    coords = [abs(c) for a in snapshot["agents"] for c in a["pos"]]
    return ROUNDING * max(coords, default=0.0) / float(snapshot["spacing"])


def violations(snapshot: dict[str, Any], tolerance: float = TOLERANCE) -> list[str]:
    """Every way the snapshot breaks an at-rest invariant; empty when the formation is valid."""
    found: list[str] = []
    if not snapshot["at_rest"]:
        why = snapshot.get("not_at_rest") or "messages, actions or waiting agents remain"
        found.append(f"not at rest: {why}")
    agents = {a["id"]: a for a in snapshot["agents"]}
    members = {i for i, a in agents.items() if a["role"] != "free"}

    # 1. exactly one leader; free agents outside the formation
    leaders = sorted(i for i in members if agents[i]["role"] == "leader")
    if len(leaders) != 1:
        found.append(f"1: expected exactly one leader, found {len(leaders)}: {leaders}")
    for i, a in agents.items():
        if a["role"] == "free" and (a["left"] is not None or a["right"] is not None):
            found.append(f"1: free agent {i} holds neighbour links")

    # 2. one consistent chain
    for i in members:
        a = agents[i]
        for side, back in (("right", "left"), ("left", "right")):
            j = a[side]
            if j is None:
                continue
            if j not in members:
                found.append(f"2: agent {i} links {side} to {j}, which is not a member")
            elif agents[j][back] != i:
                found.append(f"2: agent {i}.{side} is {j} but {j}.{back} is {agents[j][back]}")
    places = chain_positions(snapshot)
    if leaders and len(leaders) == 1:
        missing = sorted(members - set(places))
        if missing:
            found.append(f"2: members {missing} are not on the leader's chain")
        for i, (side, _) in places.items():
            role = agents[i]["role"]
            if side != "leader" and role != f"{side}_follower":
                found.append(f"2: agent {i} sits on the {side} of the leader but is a {role}")

    # 3. every member on a distinct slot of the current shape (finite positions only)
    spacing = snapshot["spacing"]
    unplaced = sorted(i for i in members if not all(math.isfinite(c) for c in agents[i]["pos"]))
    if unplaced or not (isinstance(spacing, int | float) and 0 < spacing < math.inf):
        found.append(f"3: agents {unplaced} have no finite position at spacing {spacing!r}")
        return found + _sides_and_joins(snapshot, agents, members)
    coarse = resolution(snapshot)
    if coarse > COARSEST:
        found.append(
            f"3: world positions resolve slots only to {coarse:.3g} d at spacing {spacing!r}: "
            "the snapshot cannot show the shape"
        )
        return found + _sides_and_joins(snapshot, agents, members)
    tol = tolerance + coarse
    errors = slot_errors(snapshot)
    for i, err in sorted(errors.items()):
        if err is not None and not err <= tol:  # (a NaN error is no pass)
            found.append(f"3: agent {i} is {err:.6g} d from its {snapshot['formation']} slot")
    ids = sorted(members)
    if len(ids) > 1:
        points = np.array([agents[i]["pos"] for i in ids], dtype=float) / spacing
        for a, b in sorted(cKDTree(points).query_pairs(tol)):
            found.append(f"3: agents {ids[a]} and {ids[b]} share a slot (within {tol:.3g} d)")
    return found + _sides_and_joins(snapshot, agents, members)


def _sides_and_joins(
    snapshot: dict[str, Any], agents: dict[int, dict[str, Any]], members: set[int]
) -> list[str]:
    """Invariants 4 and 5."""
    found: list[str] = []

    # 4. sides differ by at most one (line, wedge); a column is one chain behind the leader
    left = sum(1 for i in members if agents[i]["role"] == "left_follower")
    right = sum(1 for i in members if agents[i]["role"] == "right_follower")
    if snapshot["formation"] == "column":
        if left:
            found.append(f"4: a column has {left} left followers; it must be one chain")
    elif abs(left - right) > 1:
        found.append(f"4: {left} left and {right} right followers differ by more than one")

    # 5. every agent that met the formation is in it
    free = sorted(i for i, a in agents.items() if a["role"] == "free")
    if free:
        found.append(f"5: agents {free} never joined")
    metrics = snapshot.get("metrics", {})
    joins = metrics.get("joins")
    lost = metrics.get("failures", 0) + metrics.get("leaves", 0) - metrics.get("free_failures", 0)
    lost += metrics.get("dissolved", 0) - metrics.get("reseeds", 0)  # (section 11)
    if joins is not None and joins - lost != len(members) - 1:
        found.append(f"5: {joins} joins and {lost} departures recorded for {len(members)} members")
    return found
