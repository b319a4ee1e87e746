"""Small functions the kernel's action forms call, inlined by numba into the one kernel.

Each mirrors a method of ``FormationAgent``, ``actions.set_counts`` or a book of the ``Ledger``
over the arrays of ``layout`` (the translated actions call them: ``translate.py``). The
generated kernel module embeds this file's text after the marker below, so a change here
changes the generated file and so its numba cache.
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from model.engine.compiled.layout import (
    ALIGNMENT_LEFT,
    ALIGNMENT_RIGHT,
    BAL,
    BALANCE_BALANCED,
    BALANCE_LEFT_UNBALANCED,
    BALANCE_RIGHT_UNBALANCED,
    BALANCE_SEMI_BALANCED,
    HASOFF,
    JL,
    LC,
    LCJ,
    LEADER,
    LN,
    LOG_BALANCE,
    LOG_JOIN,
    MET_LEADER,
    MET_LEFT,
    MET_RIGHT,
    NLOG,
    NMEMBERS,
    NORD,
    NOSIDE,
    ORDH,
    RC,
    REASSIGN,
    ROLE_FOLLOWER,
    ROLE_LEADER,
    RT,
    SF,
    SIDE_LEFT,
    SIDE_RIGHT,
    SIGNAL_ANSWER_B,
    SIGNAL_ANSWER_C,
    SIGNAL_ANSWER_D,
    STATUS_IN_FORMATION,
    SWITCH_ORDERS,
    SWITCHES,
    A,
    B,
    R,
)

# --- kernel helpers ---


@intrinsic
def prefetch(typingctx, array, row, column):
    """Ask the CPU to bring ``array[row, column]``'s cache line in (no load, no wait)."""

    def codegen(context, builder, signature, args):
        kind = signature.args[0]
        view = context.make_array(kind)(context, builder, args[0])
        where = cgutils.get_item_pointer2(
            context, builder, data=view.data, shape=cgutils.unpack_tuple(builder, view.shape),
            strides=cgutils.unpack_tuple(builder, view.strides), layout=kind.layout,
            inds=[args[1], args[2]], wraparound=False,
        )  # fmt: skip
        byte, word = ir.IntType(8).as_pointer(), ir.IntType(32)
        hint = ir.FunctionType(ir.VoidType(), [byte, word, word, word])
        fn = cgutils.get_or_insert_function(builder.module, hint, "llvm.prefetch.p0i8")
        builder.call(fn, [builder.bitcast(where, byte), word(0), word(3), word(1)])  # read, keep
        return context.get_dummy_value()

    return types.void(array, row, column), codegen


@njit(inline="never")
def neighbour(G, a, side):
    """LeftN or RightN (-1 for none, or for no side)."""
    if side == SIDE_LEFT:
        return G[a, LN]
    if side == SIDE_RIGHT:
        return G[a, RT]
    return -1


@njit(inline="never")
def set_neighbour(G, a, side, x):
    """Store an address as LeftN, else RightN (as FormationAgent.set_neighbour)."""
    if side == SIDE_LEFT:
        G[a, LN] = x
    else:
        G[a, RT] = x


@njit(inline="never")
def is_leader(G, a):
    """In formation with R = leader."""
    return G[a, SF] == STATUS_IN_FORMATION and G[a, R] == ROLE_LEADER


@njit(inline="never")
def inward_side(G, a):
    """The side towards the leader (none for the leader)."""
    if G[a, R] == ROLE_LEADER:
        return NOSIDE
    return SIDE_LEFT if G[a, A] == ALIGNMENT_RIGHT else SIDE_RIGHT


@njit(inline="never")
def outward_side(G, a):
    """The side away from the leader (none for the leader)."""
    if G[a, R] == ROLE_LEADER:
        return NOSIDE
    return SIDE_RIGHT if G[a, A] == ALIGNMENT_RIGHT else SIDE_LEFT


@njit(inline="never")
def join_side(G, a):
    """Where a newcomer meeting this member goes."""
    if G[a, R] == ROLE_FOLLOWER and G[a, A] == ALIGNMENT_LEFT:
        return SIDE_LEFT
    return SIDE_RIGHT


@njit(inline="never")
def side_of(G, a, x):
    """Which neighbour slot holds this address, if any."""
    if x < 0:
        return NOSIDE
    if x == G[a, LN]:
        return SIDE_LEFT
    if x == G[a, RT]:
        return SIDE_RIGHT
    return NOSIDE


@njit(inline="never")
def set_counts(G, a, diff):
    """The leader's counters and B from a left-minus-right count (actions.set_counts)."""
    G[a, LC] = max(diff, 0)
    G[a, RC] = max(-diff, 0)
    if diff == 0:
        G[a, B] = BALANCE_BALANCED
    elif diff == 1 or diff == -1:
        G[a, B] = BALANCE_SEMI_BALANCED
    elif diff > 0:
        G[a, B] = BALANCE_LEFT_UNBALANCED
    else:
        G[a, B] = BALANCE_RIGHT_UNBALANCED


@njit(inline="never")
def move_by(X, a, dx, dy):
    """Move by (dx, dy) in the formation frame (no timed moves in this engine)."""
    if dx == 0 and dy == 0:
        return
    X[a, 0] += dx
    X[a, 1] += dy


@njit(inline="never")
def place_at(G, X, a, x, y):
    """Take a slot (FormationAgent.place; no timed moves in this engine)."""
    X[a, 0] = x
    X[a, 1] = y
    G[a, HASOFF] = 1


@njit(inline="never")
def fresh(P, PFS, PDEF, k):
    """Row k of the payload scratch becomes a new default Payload, used for its destination."""
    P[k, :] = PDEF
    PFS[k] = 1


@njit(inline="never")
def log_event(LOG, LOGT, C, kind, x, size, role, side, now):
    """One record for the ledger (a join or a balance), in the order they happen."""
    k = C[NLOG]
    LOG[k, 0] = kind
    LOG[k, 1] = x
    LOG[k, 2] = size
    LOG[k, 3] = role
    LOG[k, 4] = side
    LOGT[k] = now
    C[NLOG] = k + 1


@njit(inline="never")
def pop_order(G, C, ORDQ, a):
    """The agent's next switch order (``agent.orders.popleft()``)."""
    target = ORDQ[C[ORDH]]
    C[ORDH] += 1
    G[a, NORD] -= 1
    return target


# --- the ledger's books (model.protocol.ledger.Ledger), as the kernel keeps them ---
@njit(inline="never")
def record_join(LOG, LOGT, C, a, sig, now):
    """Ledger.record_join: a newcomer has taken its place (logged for the ledger)."""
    if sig == SIGNAL_ANSWER_B:
        role = MET_LEADER
    elif sig == SIGNAL_ANSWER_C:
        role = MET_RIGHT
    else:
        role = MET_LEFT
    side = SIDE_LEFT if sig == SIGNAL_ANSWER_D else SIDE_RIGHT
    log_event(LOG, LOGT, C, LOG_JOIN, a, C[NMEMBERS], role, side, now)
    C[NMEMBERS] += 1
    C[JL + side] += 1


@njit(inline="never")
def record_balance(G, LOG, LOGT, C, a, now):
    """Ledger.record_balance: a balance starts; the number of its cause."""
    log_event(LOG, LOGT, C, LOG_BALANCE, G[a, LCJ], 0, 0, 0, now)
    G[a, LCJ] = -1
    C[BAL] += 1
    C[REASSIGN] += 1
    return C[BAL] - 1


@njit(inline="never")
def note_new_leader(C, a):
    """Ledger.note_new_leader."""
    C[LEADER] = a


@njit(inline="never")
def note_takeover(C, a):
    """Ledger.note_takeover."""
    C[LEADER] = a
    C[REASSIGN] += 1


@njit(inline="never")
def record_switch_order(C):
    """Ledger.record_switch_order: the number of the switch's cause."""
    C[SWITCH_ORDERS] += 1
    return C[SWITCH_ORDERS] - 1


@njit(inline="never")
def record_switch_start(C):
    """Ledger.record_switch_start."""
    C[SWITCHES] += 1
