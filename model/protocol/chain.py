"""Where a member sits in the chain, found by walking its links towards the leader."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from model.protocol.state import Alignment, Status

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent


def chain_place(members: Sequence[FormationAgent], member: FormationAgent) -> tuple[str, int]:
    """A member's side (leader, left, right) and hops to the leader; ("unknown", -1) if none.

    Walks inwards from the member; a newcomer still being spliced in on the way counts as a
    hop (its inner member is the one splicing it in). Unknown while the leader role is in transit.
    """
    if member.is_leader:
        return ("leader", 0)
    side = "left" if member.A is Alignment.LEFT else "right"
    previous, current, hops = None, member, 0
    while current is not None and hops <= len(members):
        if current.is_leader:
            return (side, hops)
        if current.SF is Status.FREE:
            nxt = next(
                (
                    m
                    for m in members
                    if m is not previous
                    and (m.busy_with is current or current in (m.left_n, m.right_n))
                ),
                None,
            )
        else:
            nxt = current.neighbour(current.inward_side)
        previous, current, hops = current, nxt, hops + 1
    return ("unknown", -1)
