"""The five at-rest invariants of PROTOCOL-NOTES, checked on a snapshot."""

from __future__ import annotations

from typing import Any

from model.world.shape import chain_positions, slot_errors

TOLERANCE = 1e-6


def violations(snapshot: dict[str, Any], tolerance: float = TOLERANCE) -> list[str]:
    """Every way the snapshot breaks an at-rest invariant; empty when the formation is valid."""
    found: list[str] = []
    if not snapshot["at_rest"]:
        found.append("not at rest: messages, actions or waiting agents remain")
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

    # 3. every member on a distinct slot of the current shape
    errors = slot_errors(snapshot)
    for i, err in sorted(errors.items()):
        if err is not None and err > tolerance:
            found.append(f"3: agent {i} is {err:.6g} d from its {snapshot['formation']} slot")
    seen: dict[tuple[float, float], int] = {}
    for i in sorted(members):
        key = tuple(round(c, 6) for c in agents[i]["pos"])
        if key in seen:
            found.append(f"3: agents {seen[key]} and {i} share the slot {list(key)}")
        seen[key] = i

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
    lost = metrics.get("failures", 0) + metrics.get("leaves", 0)
    if joins is not None and joins - lost != len(members) - 1:
        found.append(f"5: {joins} joins and {lost} departures recorded for {len(members)} members")
    return found
