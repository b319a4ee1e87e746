"""The plan of one applied join: its hop counts, when its last message is due, and its balance.

docs/protocol.md sections 7 and 9 give the message pattern of a join into a quiet formation
and of the balance it may trigger; this computes the pattern's sizes from the chain's shape.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from model.engine.waves.hops import HopClock
from model.engine.waves.store import ChainStore
from model.protocol.state import Formation

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent


@dataclass(frozen=True)
class BalancePlan:
    """The balance a join triggers: the heavy side, its length and the imbalance handed on."""

    hs: int  # the heavy side: -1 left, +1 right
    h: int  # members on the heavy side
    imbalance: int  # the new leader's side difference


@dataclass(frozen=True)
class JoinPlan:
    """Hop counts of a join met at chain index ``i_met``, and the time of its last message."""

    i_met: int
    js: int  # the join side: -1 left, +1 right
    s: int  # 1 when the met member has an outer neighbour (a split)
    a: int  # hops until the newcomer has its place
    j: int  # hops from the met member to the leader
    q: int  # members on the join side
    other: int  # members on the other side
    outer: int  # members outside the met one
    d1: int  # the leader's side difference after the join
    balance: BalancePlan | None
    clock: HopClock
    end_time: float


def plan_join(
    store: ChainStore,
    member: FormationAgent,
    walked: tuple[FormationAgent | None, int],
    leader: FormationAgent,
    now: float,
    latency: float,
) -> JoinPlan | None:
    """The plan of a join meeting ``member``; None if it is not a plain one (send messages)."""
    f = store.formation
    if member.F is not f or leader.F is not f:
        return None
    c, lo, hi = store.c, store.lo, store.hi
    walked_member, i_met = walked
    if walked_member is not member or store.at(i_met) is not member:
        i_met = store.index(member)
    if i_met < 0:
        return None
    js = -1 if i_met < c else 1  # the join side: right of the leader and right followers
    s = 1 if store.at(i_met + js) is not None else 0
    a = 2 + 2 * s
    j = abs(i_met - c)
    q, other = (hi - 1 - c, c - lo) if js > 0 else (c - lo, hi - 1 - c)
    outer = q - j
    t_lead = a + 1 + j
    end = max(a + outer, t_lead + other)
    balance = None
    if f is not Formation.COLUMN:
        d0 = leader.left_count - leader.right_count
        if abs(d0) > 1:
            return None
        d1 = d0 + (1 if js < 0 else -1)
        if abs(d1) >= 2:
            hs = 1 if d1 < 0 else -1  # the heavy side: right-unbalanced sends right
            imbalance = d1 - 2 if d1 > 0 else d1 + 2
            if abs(imbalance) >= 2:
                return None
            h = (q + 1) if hs == js else other
            light = other if hs == js else (q + 1)
            # the balance wave (h hops in a wedge, 1 in a line), LR-Update, Update
            end_b = max(t_lead + (h if f is Formation.WEDGE else 1), t_lead + 2)
            if light >= 1 or h >= 3:
                end_b = max(end_b, t_lead + 3)
            end = max(end, end_b)
            balance = BalancePlan(hs=hs, h=h, imbalance=imbalance)
    else:
        d1 = 0
    clock = HopClock(now, latency, end)
    return JoinPlan(
        i_met=i_met, js=js, s=s, a=a, j=j, q=q, other=other, outer=outer, d1=d1,
        balance=balance, clock=clock, end_time=clock.at(end),
    )  # fmt: skip
