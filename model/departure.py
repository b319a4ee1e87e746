"""A member leaving the chain (stub for the spatial mode's timeouts, see docs/protocol.md 10).

This is an environment-level stand-in, not protocol rows: the neighbours relink and every
member is set on its slot of the closed shape at once, without messages. It runs only on a
quiet formation (``quiet``). The lead replaces it by the failures helper's graceful leave.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from model.actions import set_counts
from model.geometry import ideal_slot
from model.state import Alignment, Formation, NeighbourRole, Role, Status

if TYPE_CHECKING:
    from model.agents import FormationAgent
    from model.model import FormationModel


def chain_sides(model: FormationModel) -> tuple[list[FormationAgent], list[FormationAgent]]:
    """The members left and right of the leader, innermost first, by the links."""
    leader = model.leader_agent
    sides: list[list[FormationAgent]] = []
    for side in ("left", "right"):
        out: list[FormationAgent] = []
        current = leader.neighbour(side)
        while current is not None and current not in out and current is not leader:
            out.append(current)
            current = current.neighbour(side)
        sides.append(out)
    return sides[0], sides[1]


def chain_place(model: FormationModel, member: FormationAgent) -> tuple[str, int]:
    """A member's side (leader, left, right) and hops to the leader; ("unknown", -1) if none.

    Walks inwards from the member; a newcomer still being spliced in on the way counts as a
    hop (its inner member is the one splicing it in). Unknown while the leader role is in transit.
    """
    if member.is_leader:
        return ("leader", 0)
    side = "left" if member.A is Alignment.LEFT else "right"
    previous, current, hops = None, member, 0
    while current is not None and hops <= len(model.members):
        if current.is_leader:
            return (side, hops)
        if current.SF is Status.FREE:
            nxt = next(
                (
                    m
                    for m in model.members
                    if m is not previous
                    and (m.busy_with is current or current in (m.left_n, m.right_n))
                ),
                None,
            )
        else:
            nxt = current.neighbour(current.inward_side)
        previous, current, hops = current, nxt, hops + 1
    return ("unknown", -1)


def quiet(model: FormationModel) -> bool:
    """Nothing in flight and nobody busy: the stub may relink without racing a wave."""
    return (
        model.network.idle
        and not model._pending_orders
        and all(
            a.ready and not a.deferred and not a.held and not a.switching and not a.orders
            for a in model.members
        )
    )


def leave_chain(model: FormationModel, agent: FormationAgent) -> None:
    """Take a member out of the chain, close the shape around it, and make it free."""
    left, right = chain_sides(model)
    leader = model.leader_agent
    if agent is leader:
        heavy = right if len(right) >= len(left) else left
        leader = heavy.pop(0)
        leader.R = Role.LEADER
        model.note_new_leader(leader)
    elif agent in left:
        left.remove(agent)
    else:
        right.remove(agent)
    _relink(leader, left, right)
    diff = len(left) - len(right)
    set_counts(leader, diff % 2 if leader.F is Formation.COLUMN else diff)
    leader.last_counted_join = -1
    for side, members in (("left", left), ("right", right)):
        for i, member in enumerate(members, start=1):
            sx, sy = ideal_slot(leader.F, side, i)
            tx, ty = leader.offset[0] + sx, leader.offset[1] + sy
            member.move_by(tx - member.offset[0], ty - member.offset[1])
    _make_free(model, agent)
    model.controller.run_internal(leader)


def _relink(
    leader: FormationAgent, left: list[FormationAgent], right: list[FormationAgent]
) -> None:
    """Links, roles and alignments of the closed chain."""
    for side, members in (("left", left), ("right", right)):
        other = "right" if side == "left" else "left"
        inner = leader
        for member in members:
            inner.set_neighbour(side, member)
            member.set_neighbour(other, inner)
            member.R = Role.FOLLOWER
            member.A = Alignment.LEFT if side == "left" else Alignment.RIGHT
            member.RN = NeighbourRole.LEADER if inner is leader else NeighbourRole.FOLLOWER
            inner = member
        inner.set_neighbour(side, None)


def _make_free(model: FormationModel, agent: FormationAgent) -> None:
    """The departed agent's state: free, unlinked, out of the member list."""
    agent.sync_position()  # a member on a detour keeps the point it has reached
    agent.SF = Status.FREE
    agent.R = Role.LEADER
    agent.left_n = agent.right_n = None
    agent.offset = None
    agent.left_count = agent.right_count = 0
    agent.last_counted_join = -1
    model.members.remove(agent)
    model.departures.append({"time": model.time, "agent": agent.unique_id})
