"""Where a member sits in the chain, and whether the formation is quiet (spatial mode helpers)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from model.protocol.state import Alignment, Status

if TYPE_CHECKING:
    from model.model import FormationModel
    from model.protocol.agents import FormationAgent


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
