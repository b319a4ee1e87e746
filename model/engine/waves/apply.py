"""A planned join and its balance applied at once: every effect, count and record of its messages.

What the per-message engine would leave after delivering the join's messages one by one
(docs/protocol.md sections 7 and 9): the rows fired, the messages counted by signal and cause,
the newcomer linked in, every member's wave moves (lazily, in the store), the leader's counts,
and for a balance the roles handed on. ``set_counts`` is shared with the rows' own actions.
"""

from __future__ import annotations

from collections import defaultdict
from typing import TYPE_CHECKING

from model.engine.waves.plan import BalancePlan, JoinPlan
from model.engine.waves.store import ChainStore
from model.protocol.actions import set_counts
from model.protocol.messages import Message
from model.protocol.state import Alignment, Balance, Formation, NeighbourRole, Role, Signal, Status

if TYPE_CHECKING:
    from model.engine.network import Network
    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger

LEFT, RIGHT = "left", "right"


def apply_join(
    store: ChainStore,
    plan: JoinPlan,
    newcomer: FormationAgent,
    member: FormationAgent,
    ledger: Ledger,
    fired: defaultdict[str, int],
    network: Network,
) -> None:
    """Every effect, count and record of the planned join, as if delivered one by one."""
    f = store.formation
    js, s, j, other, outer = plan.js, plan.s, plan.j, plan.other, plan.outer
    i_met = plan.i_met
    met_is_leader = member.R is Role.LEADER
    met_left = js < 0
    cause = ("join", newcomer.join_index)
    x_met, y_met, _ = store.one(member.unique_id, i_met)
    outer_nb = store.at(i_met + js)

    # --- messages and rows of the join (docs/protocol.md section 7) -----------------
    answer = (
        Signal.ANSWER_B if met_is_leader else (Signal.ANSWER_D if met_left else Signal.ANSWER_C)
    )
    row = "c" if met_is_leader else ("e" if met_left else "d")
    fired["b"] += 1
    if s:
        fired["x5"] += 1
        fired["x6"] += 1
        fired[row + "'"] += 1
    else:
        fired[row] += 1
    fired["f" if met_is_leader else ("h" if met_left else "g")] += 1
    inner = max(j - 1, 0)
    if met_left:
        forward, move = Signal.R_FORWARD, Signal.L_MOVE
        rows = (("q", 0 if met_is_leader else 1), ("l", inner), ("m", 1), ("p", other))
        move_row = "t"
    else:
        forward, move = Signal.L_FORWARD, Signal.R_MOVE
        rows = (("q", 0 if met_is_leader else 1), ("i", inner), ("j", 1), ("o", other))
        move_row = "s"
    for label, k in (*rows, (move_row, outer)):
        _add(fired, label, k)
    sent = [(Signal.REQUEST_INFO, 1), (answer, 1), (forward, j + 1 + other), (move, outer)]
    if s:
        sent += [(Signal.SPLIT, 1), (Signal.SPLIT_ACK, 1)]
    count_sent(network, sent, cause)

    # --- the newcomer takes its place --------------------------------------------
    join_side, inward = (LEFT, RIGHT) if met_left else (RIGHT, LEFT)
    newcomer.F = member.F
    ledger.record_join(newcomer, Message(answer, member, newcomer, cause))
    ledger.joins[newcomer.join_index]["time"] = plan.clock.at(plan.a)
    newcomer.SF = Status.IN_FORMATION
    newcomer.R = Role.FOLLOWER
    newcomer.A = Alignment.LEFT if met_left else Alignment.RIGHT
    newcomer.RN = NeighbourRole.LEADER if met_is_leader else NeighbourRole.FOLLOWER
    member.set_neighbour(join_side, newcomer)
    newcomer.set_neighbour(inward, member)
    newcomer.set_neighbour(join_side, outer_nb)
    if outer_nb is not None:
        outer_nb.set_neighbour(inward, newcomer)
        outer_nb.RN = NeighbourRole.FOLLOWER

    # --- the waves: every member forward one in a wedge, the outer ones shift out -----
    if f is Formation.WEDGE:
        store.y_all += 1.0
    store.r_all += 1
    store.r0[member.unique_id] += 1 + s
    if outer_nb is not None:
        store.r0[outer_nb.unique_id] += s
    if f is Formation.COLUMN:
        place = (x_met, y_met - 1.0)
    else:
        place = (x_met + (-1.0 if met_left else 1.0), y_met)
    uid = newcomer.unique_id
    store.grow(uid)
    store.agent_at[uid] = newcomer
    i_met += store.ensure_room()
    chain = store.chain
    if met_left:
        if outer:
            seg = slice(store.lo - 1, i_met - 1)
            chain[seg] = chain[store.lo : i_met].copy()
        store.lo -= 1
        i_new = i_met - 1
    else:
        if outer:
            seg = slice(i_met + 2, store.hi + 1)
            chain[seg] = chain[i_met + 1 : store.hi].copy()
        store.hi += 1
        i_new = i_met + 1
    chain[i_new] = uid
    store.set(uid, i_new, js, place[0], place[1], 1)

    # --- the leader counts the join --------------------------------------------------
    leader = ledger.leader
    if f is Formation.COLUMN:
        set_counts(leader, 0 if leader.B is Balance.SEMI_BALANCED else 1)
    else:
        set_counts(leader, plan.d1)
    leader.last_counted_join = newcomer.join_index
    if plan.balance is not None:
        apply_balance(store, plan.balance, leader, ledger, fired, network)


def apply_balance(
    store: ChainStore,
    bal: BalancePlan,
    leader: FormationAgent,
    ledger: Ledger,
    fired: defaultdict[str, int],
    network: Network,
) -> None:
    """Table 3.3 k/n, u/w (or the line's), v/x, y/z, r: applied to the heavy side at once."""
    wedge = store.formation is Formation.WEDGE
    hs, h = bal.hs, bal.h
    c = store.c
    new_leader = store.at(c + hs)
    second = store.at(c + 2 * hs)
    third = store.at(c + 3 * hs)
    first_light = store.at(c - hs)
    cause = ledger.record_balance(leader)
    set_counts(leader, 0)
    right = hs > 0
    fired["k" if right else "n"] += 1
    if wedge:
        fired["u" if right else "w"] += 1
        _add(fired, "v" if right else "x", h - 1)
    else:
        fired["u·line" if right else "w·line"] += 1
    fired["z" if right else "y"] += 1
    _add(fired, "y" if right else "z", 1 if second is not None else 0)
    _add(fired, "r", (first_light is not None) + (third is not None))
    sent = [
        (Signal.R_BALANCE if right else Signal.L_BALANCE, h if wedge else 1),
        (Signal.LR_UPDATE, 1 + (second is not None)),
        (Signal.UPDATE, (first_light is not None) + (third is not None)),
    ]
    count_sent(network, sent, cause)
    # received: the balance wave, then LR-Update and Update
    if wedge:
        store.r_side[hs + 1] += 1
        store.y_side[hs + 1] += 2.0  # F2 on every heavy-side follower
    else:
        store.r0[new_leader.unique_id] += 1
    store.r0[leader.unique_id] += 1
    for agent in (second, first_light, third):
        if agent is not None:
            store.r0[agent.unique_id] += 1
    # roles: the old leader joins the light side, the first heavy follower leads
    leader.R = Role.FOLLOWER
    leader.A = Alignment.LEFT if right else Alignment.RIGHT
    leader.RN = NeighbourRole.LEADER
    new_leader.R = Role.LEADER
    set_counts(new_leader, bal.imbalance)
    ledger.note_new_leader(new_leader)
    if second is not None:
        second.RN = NeighbourRole.LEADER
    for agent in (first_light, third):
        if agent is not None:
            agent.RN = NeighbourRole.FOLLOWER
    store.move_side(leader.unique_id, c, -hs)
    store.move_side(new_leader.unique_id, c + hs, 0)
    store.c = c + hs


def count_sent(network: Network, sent: list[tuple[Signal, int]], cause: tuple[str, int]) -> None:
    """Count messages as the network does at sending."""
    by_signal = network.signal_counts
    total = 0
    for signal, k in sent:
        if k:
            by_signal[signal.value] += k
            total += k
    network.total += total
    network.cause_counts[cause] += total


def _add(counter: defaultdict, key: object, k: int) -> None:
    """Add k to a counter, leaving absent keys absent when k is 0 (as one-by-one counting)."""
    if k:
        counter[key] += k
