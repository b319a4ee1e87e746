"""The actions of Table 3.1 (and the added ones) and the guard predicates the rows name.

An action reads the received message and the outgoing payload (``ctx.out``, a copy of the
received one) and changes the agent or the payload. Distances are in units of d.

Each is written once: the compiled engine translates these functions and the predicates'
lambdas into its kernel (``model/engine/compiled/translate.py``, which names the Python it
accepts and refuses the rest with the row), so they keep to plain statements over the agent,
the message, the payload and the ledger.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import TYPE_CHECKING

from model.protocol.messages import Cause, Message, Payload
from model.protocol.state import Alignment, Balance, Formation, NeighbourRole, Signal

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent
    from model.protocol.ledger import Ledger

LEFT, RIGHT = "left", "right"


class Context:
    """What one firing of a row works on."""

    __slots__ = ("agent", "cause", "deferred", "ledger", "msg", "out", "payload_for", "targets")

    def __init__(
        self,
        ledger: Ledger,
        agent: FormationAgent,
        msg: Message,
        out: Payload,
        cause: Cause,
        targets: dict[str, FormationAgent | None] | None = None,
        payload_for: dict[str, Payload] | None = None,
        deferred: bool = False,
    ) -> None:
        self.ledger = ledger
        self.agent = agent
        self.msg = msg
        self.out = out
        self.cause = cause
        self.targets: dict[str, FormationAgent | None] = {} if targets is None else targets
        self.payload_for: dict[str, Payload] = {} if payload_for is None else payload_for
        self.deferred = deferred


def balance_of(diff: int) -> Balance:
    """B from the leader's left-minus-right count."""
    if diff == 0:
        return Balance.BALANCED
    if abs(diff) == 1:
        return Balance.SEMI_BALANCED
    return Balance.LEFT_UNBALANCED if diff > 0 else Balance.RIGHT_UNBALANCED


def set_counts(agent: FormationAgent, diff: int) -> None:
    """Store a left-minus-right count as the thesis's two counters, reset when equal."""
    agent.left_count, agent.right_count = max(diff, 0), max(-diff, 0)
    agent.B = balance_of(diff)


# --- movement (Table 3.1) ----------------------------------------------------------------
def act_f(ctx: Context) -> None:
    """F: go forward one position, in a wedge (section 3.2: line and column only relink)."""
    if ctx.agent.F is Formation.WEDGE:
        ctx.agent.move_by(0.0, 1.0)


def act_f2(ctx: Context) -> None:
    """F2: go forward two positions."""
    ctx.agent.move_by(0.0, 2.0)


def act_fa(ctx: Context) -> None:
    """FA: go forward the distance received in A."""
    ctx.agent.move_by(0.0, ctx.out.a)


def act_wa(ctx: Context) -> None:
    """WA: wait while the formation covers A, i.e. fall back A in the formation frame."""
    ctx.agent.move_by(0.0, -ctx.out.a)


def act_mr(ctx: Context) -> None:
    """MR: shift one slot outwards on the right (rearwards in a column)."""
    if ctx.agent.F is Formation.COLUMN:
        ctx.agent.move_by(0.0, -1.0)
    else:
        ctx.agent.move_by(1.0, 0.0)


def act_ml(ctx: Context) -> None:
    """ML: shift one slot outwards on the left."""
    ctx.agent.move_by(-1.0, 0.0)


def act_mrb(ctx: Context) -> None:
    """MRB: move right the distance B."""
    ctx.agent.move_by(ctx.out.b, 0.0)


def act_mlb(ctx: Context) -> None:
    """MLB: move left the distance B."""
    ctx.agent.move_by(-ctx.out.b, 0.0)


def act_mcb(ctx: Context) -> None:
    """MCB: move B to the right if C is even, else to the left."""
    sign = 1.0 if ctx.out.c % 2 == 0 else -1.0
    ctx.agent.move_by(sign * ctx.out.b, 0.0)


def _place(ctx: Context, dx: float) -> None:
    """Take the place beside the answering member (behind it in a column)."""
    agent, pay = ctx.agent, ctx.msg.payload
    agent.F = pay.formation
    ox, oy = pay.offset
    if agent.F is Formation.COLUMN:
        agent.place((ox, oy - 1.0))
    else:
        agent.place((ox + dx, oy))


def act_mr_place(ctx: Context) -> None:
    """MR (rows f, g): move to the right of the answering member, or behind it in a column."""
    _place(ctx, 1.0)


def act_ml_place(ctx: Context) -> None:
    """ML (row h): move to the left of the answering member."""
    _place(ctx, -1.0)


# --- distances and counters carried by the message (Table 3.1) ---------------------------
def _setter(**values: float) -> Callable[[Context], None]:
    def apply(ctx: Context) -> None:
        for name, value in values.items():
            setattr(ctx.out, name, value)

    apply.__doc__ = "Initialise " + ", ".join(f"{k} = {v}" for k, v in values.items())
    apply.values = values  # type: ignore[attr-defined]  # (its kernel form is made from them)
    return apply


def act_a_inc(ctx: Context) -> None:
    """A++: increase A by d."""
    ctx.out.a += 1.0


def act_c_inc(ctx: Context) -> None:
    """C++: increase the counter by one."""
    ctx.out.c += 1


def act_a_if_even(ctx: Context) -> None:
    """A+ on even hops: increase A by d when the (grown) counter is even."""
    if ctx.out.c % 2 == 0:
        ctx.out.a += 1.0


def act_b_if_odd(ctx: Context) -> None:
    """B+: increase B by d when the (grown) counter is odd."""
    if ctx.out.c % 2 != 0:
        ctx.out.b += 1.0


def act_b_from_index(ctx: Context) -> None:
    """B := i, this follower's index on its side, counted by the wave (column entry)."""
    out = ctx.out
    if ctx.agent.A is Alignment.LEFT:
        out.i_left += 1
        out.b = float(out.i_left)
    else:
        out.i_right += 1
        out.b = float(out.i_right)


def act_a_from_counter(ctx: Context) -> None:
    """A := C, the wait that brings a line member to column position C."""
    ctx.out.a = float(ctx.out.c)


def act_a_from_counter_minus_b(ctx: Context) -> None:
    """A := C - B, the wait that brings a wedge member to column position C."""
    ctx.out.a = float(ctx.out.c) - ctx.out.b


# --- addresses (Table 3.1) ----------------------------------------------------------------
def act_lnsa(ctx: Context) -> None:
    """LNSA: store the sender's address as left neighbour."""
    ctx.agent.left_n = ctx.msg.sender


def act_rnsa(ctx: Context) -> None:
    """RNSA: store the sender's address as right neighbour."""
    ctx.agent.right_n = ctx.msg.sender


def act_lnln(ctx: Context) -> None:
    """LNLN: store the received left-neighbour address as left neighbour."""
    ctx.agent.left_n = ctx.msg.payload.ln


def act_rnrn(ctx: Context) -> None:
    """RNRN: store the received right-neighbour address as right neighbour."""
    ctx.agent.right_n = ctx.msg.payload.rn


# --- negotiation (added concurrency control, docs/protocol.md) ---------------------------
def act_broadcast(ctx: Context) -> None:
    """B: the discovery signal; here addressed to the member that was met."""
    ctx.targets["met"] = ctx.msg.sender


def act_answer_info(ctx: Context) -> None:
    """Fill the answer: this member's position, formation and neighbour addresses."""
    agent, out = ctx.agent, ctx.out
    out.offset = (agent.offset[0], agent.offset[1])
    out.formation = agent.F
    out.ln, out.rn = agent.left_n, agent.right_n
    out.epoch = agent.epoch


def act_commit_sender(ctx: Context) -> None:
    """Commit the link: the requester becomes the neighbour on the join side."""
    ctx.agent.set_neighbour(ctx.agent.join_side, ctx.msg.sender)


def act_commit_newcomer(ctx: Context) -> None:
    """Commit the link to the newcomer whose split just completed, and stop being busy."""
    agent = ctx.agent
    newcomer = agent.busy_with
    agent.busy_with = None
    agent.set_neighbour(agent.join_side, newcomer)
    ctx.targets["newcomer"] = newcomer


def act_busy(ctx: Context) -> None:
    """Start a split: remember the newcomer and tell the outer neighbour who it is."""
    ctx.agent.busy_with = ctx.msg.sender
    ctx.out.address = ctx.msg.sender


def act_adopt(ctx: Context) -> None:
    """Take the newcomer as the inner neighbour (the member it met stays beyond it)."""
    agent = ctx.agent
    inward = agent.side_of(ctx.msg.sender)
    agent.set_neighbour(inward, ctx.msg.payload.address)


def act_joined(ctx: Context) -> None:
    """Record the join in the ledger."""
    ctx.agent.epoch = ctx.msg.payload.epoch
    ctx.ledger.record_join(ctx.agent, ctx.msg)


def act_first(ctx: Context) -> None:
    """Mark the newcomer's own waves: their first receiver is the member it met."""
    ctx.out.first = True


def act_defer(ctx: Context) -> None:
    """Keep the message until the agent can act on it."""
    ctx.agent.deferred.append(ctx.msg)
    ctx.deferred = True


# --- counting and balancing -------------------------------------------------------------
def act_count(ctx: Context) -> None:
    """The leader counts a join on one side; equal counts reset (section 3.2.1)."""
    agent, msg = ctx.agent, ctx.msg
    if msg.signal is Signal.COUNT:
        side = msg.payload.side
    else:
        side = RIGHT if msg.signal is Signal.L_FORWARD else LEFT
        ctx.out.counted = True
    if msg.payload.epoch < agent.epoch:
        return  # joined before this leader's census passed its place: the census counted it
    if agent.F is Formation.COLUMN:
        set_counts(agent, 0 if agent.B is Balance.SEMI_BALANCED else 1)
    else:
        diff = agent.left_count - agent.right_count + (1 if side == LEFT else -1)
        set_counts(agent, diff)
    if msg.cause[0] == "join":
        agent.last_counted_join = msg.cause[1]


def act_jumped(ctx: Context) -> None:
    """Name the side of the uncounted join for the COUNT sent inwards."""
    side = RIGHT if ctx.msg.signal is Signal.L_FORWARD else LEFT
    ctx.payload_for["inward"] = Payload(side=side, epoch=ctx.out.epoch)
    ctx.out.counted = True


def act_handover(ctx: Context) -> None:
    """Start a balance: hand the counts to the heavier side's neighbour (k, n)."""
    agent = ctx.agent
    diff = agent.left_count - agent.right_count
    ctx.out = Payload(imbalance=diff - 2 if diff > 0 else diff + 2)
    ctx.cause = ctx.ledger.record_balance(agent)
    set_counts(agent, 0)


def act_take_lead(ctx: Context) -> None:
    """Become the leader with the counts handed over (u, w)."""
    agent = ctx.agent
    set_counts(agent, ctx.msg.payload.imbalance)
    ctx.ledger.note_new_leader(agent)
    ctx.payload_for["both"] = Payload()


# --- switching ----------------------------------------------------------------------------
def act_start_hold(ctx: Context) -> None:
    """Take the next switch order: hold joins and wait until both sides report quiet."""
    agent = ctx.agent
    agent.switch_target = agent.orders.popleft()
    agent.switching = True
    agent.held = True
    agent.awaiting = Counter()
    for side in (LEFT, RIGHT):
        if agent.neighbour(side) is not None:
            agent.awaiting[side] = 1
    ctx.cause = ctx.ledger.record_switch_order(agent)
    agent.switch_cause = ctx.cause
    ctx.out = Payload()


def act_cross(ctx: Context) -> None:
    """A join wave passes the holding leader to one side: hold that side again behind it."""
    agent = ctx.agent
    if agent.switching:
        side = LEFT if ctx.msg.signal is Signal.L_FORWARD else RIGHT
        neighbour = agent.neighbour(side)
        if neighbour is not None:
            agent.awaiting[side] += 1
            ctx.targets["rehold"] = neighbour
            ctx.payload_for["rehold"] = Payload()


def act_switch_cause(ctx: Context) -> None:
    """The switch wave is accounted to the order that started it."""
    ctx.cause = ctx.agent.switch_cause


def act_hold(ctx: Context) -> None:
    """Hold joins until the switch passes."""
    ctx.agent.held = True


def act_release(ctx: Context) -> None:
    """The switch has passed: answer joins again."""
    ctx.agent.held = False


def act_held_side(ctx: Context) -> None:
    """One side has answered that it is held."""
    side = ctx.agent.side_of(ctx.msg.sender)
    if side is not None:
        ctx.agent.awaiting[side] -= 1
        if ctx.agent.awaiting[side] <= 0:
            del ctx.agent.awaiting[side]


def act_end_switch(ctx: Context) -> None:
    """The leader has sent the switch: stop holding; counts follow the new shape."""
    agent = ctx.agent
    agent.switching = False
    agent.held = False
    if agent.switch_target is Formation.COLUMN:
        set_counts(agent, (agent.left_count - agent.right_count) % 2)
    ctx.ledger.record_switch_start(agent)


def act_zip_leader(ctx: Context) -> None:
    """Entering a column: the leader starts one wave that zigzags L1, R1, L2, R2 ..."""
    agent = ctx.agent
    first_left, first_right = agent.left_n, agent.right_n
    ctx.out = Payload(c=1)
    if first_left is not None:
        ctx.targets["next"] = first_left
        ctx.out.address = first_right
    else:
        ctx.targets["next"] = first_right
    agent.left_n = None
    agent.right_n = ctx.targets["next"]


def act_zip(ctx: Context) -> None:
    """Entering a column: link behind the sender, ahead of the next member in the zigzag."""
    agent, out = ctx.agent, ctx.out
    own_next = agent.neighbour(agent.outward_side)
    succ = ctx.msg.payload.address
    back = succ if succ is not None else own_next
    agent.left_n, agent.right_n = ctx.msg.sender, back
    agent.A = Alignment.RIGHT
    agent.RN = NeighbourRole.LEADER if ctx.msg.payload.c == 1 else NeighbourRole.FOLLOWER
    out.address = own_next if succ is not None else None
    ctx.targets["next"] = back


def act_unzip_leader(ctx: Context) -> None:
    """Leaving a column: the first member goes left; the right neighbour comes by LINK."""
    agent = ctx.agent
    first = agent.right_n
    ctx.targets["next"] = first
    ctx.out.address = agent
    agent.left_n = first
    agent.right_n = None
    agent.pending_side = RIGHT if first is not None else None
    agent.link_from = first
    set_counts(agent, 1 if agent.B is Balance.SEMI_BALANCED else 0)


def act_unzip(ctx: Context) -> None:
    """Leaving a column: odd counters go left, even right; link to the member two ahead.

    The member two ahead learns this address from a LINK sent here, after this member has
    switched, so nothing reaches it on the new link before its own switch wave. The last
    member tells the one ahead of it that nobody will follow on its side.
    """
    agent, pay = ctx.agent, ctx.msg.payload
    old_next = agent.right_n
    inward = pay.address
    agent.A = Alignment.LEFT if pay.c % 2 else Alignment.RIGHT
    agent.RN = NeighbourRole.LEADER if pay.c <= 2 else NeighbourRole.FOLLOWER
    agent.set_neighbour(agent.inward_side, inward)
    agent.set_neighbour(agent.outward_side, None)
    agent.pending_side = agent.outward_side if old_next is not None else None
    agent.link_from = old_next  # the wave goes on there; the Link comes back from that way
    ctx.targets["next"] = old_next
    ctx.out.address = ctx.msg.sender
    ctx.targets["two_ahead"] = inward if pay.c >= 2 else None
    ctx.payload_for["two_ahead"] = Payload(address=agent)
    ctx.targets["tail"] = ctx.msg.sender if old_next is None else None
    ctx.payload_for["tail"] = Payload(address=None)


def act_link(ctx: Context) -> None:
    """Store the new outer neighbour's address sent back by the member behind."""
    agent = ctx.agent
    agent.set_neighbour(agent.pending_side, ctx.msg.payload.address)
    agent.pending_side = None
    agent.link_from = None


# --- failures, graceful leave and heal (docs/protocol.md section 11) -------------------------
def act_depart(ctx: Context) -> None:
    """Leave the formation: tell both neighbours who is beyond, then drop every link."""
    agent = ctx.agent
    notice = Payload(ln=agent.left_n, rn=agent.right_n, clean=ctx.msg.payload.clean)
    ctx.targets["was_left"], ctx.targets["was_right"] = agent.left_n, agent.right_n
    ctx.payload_for["was_left"] = ctx.payload_for["was_right"] = notice
    agent.left_n = agent.right_n = None


def act_discount(ctx: Context) -> None:
    """The leader counts a member lost on one side (a column keeps only the parity)."""
    agent, msg = ctx.agent, ctx.msg
    side = msg.payload.side if msg.signal is Signal.LOST else agent.side_of(msg.sender)
    if msg.signal is Signal.LOST and msg.payload.epoch < agent.epoch:
        return  # lost before this leader's census passed: the census did not count it
    if agent.F is Formation.COLUMN:
        set_counts(agent, 0 if agent.B is Balance.SEMI_BALANCED else 1)
    else:
        diff = agent.left_count - agent.right_count + (-1 if side == LEFT else 1)
        set_counts(agent, diff)


def act_bridge(ctx: Context) -> None:
    """Relink past the gone neighbour to the member beyond it (from its last beacon or notice)."""
    agent, pay = ctx.agent, ctx.msg.payload
    side = agent.side_of(ctx.msg.sender)
    beyond = pay.rn if side == RIGHT else pay.ln
    agent.set_neighbour(side, beyond)
    ctx.targets["bridge"] = beyond
    ctx.payload_for["bridge"] = Payload(
        c=0 if agent.is_leader else 1, fits=_slot(agent), formation=agent.F
    )


def act_lost(ctx: Context) -> None:
    """Name the side that lost a member for the Lost sent inwards."""
    ctx.payload_for["inward"] = Payload(side=str(ctx.agent.A), epoch=ctx.agent.epoch)


def act_shift_in(ctx: Context) -> None:
    """Shift one slot inwards, into the place the member ahead vacated."""
    agent = ctx.agent
    if agent.F is Formation.COLUMN:
        agent.move_by(0.0, 1.0)
    else:
        dx = -1.0 if agent.A is Alignment.RIGHT else 1.0
        agent.move_by(dx, 1.0 if agent.F is Formation.WEDGE else 0.0)
    ctx.out.fits, ctx.out.formation = _slot(agent), agent.F


def _slot(agent: FormationAgent) -> tuple[float, float]:
    return (agent.offset[0], agent.offset[1])


def fits_behind(agent: FormationAgent, pay: Payload) -> bool:
    """A Close fits: shifted one slot in, the member sits one slot outside the sender's."""
    if pay.fits is None or pay.formation is not agent.F:
        return False
    if agent.F is Formation.COLUMN:
        out, drop = 0.0, 1.0
    else:
        out = 1.0 if agent.A is Alignment.RIGHT else -1.0
        drop = 1.0 if agent.F is Formation.WEDGE else 0.0
    x, y = agent.offset  # where it sits now; shifted in it sits at (x - out, y + drop)
    fx, fy = pay.fits
    return abs(x - out - (fx + out)) < 1e-9 and abs(y + drop - (fy - drop)) < 1e-9


def act_link_in(ctx: Context) -> None:
    """Store the sender as the neighbour towards the leader (a Close or Crown awaited is in)."""
    agent = ctx.agent
    agent.set_neighbour(agent.inward_side, ctx.msg.sender)
    agent.awaits = None


def act_await_inner(ctx: Context) -> None:
    """Wait for the Close of the member beyond the gone one, whose address its beacon gave."""
    agent, pay = ctx.agent, ctx.msg.payload
    agent.awaits = pay.ln if agent.inward_side == LEFT else pay.rn


def act_await_right(ctx: Context) -> None:
    """Wait for the Crown of the gone leader's right follower."""
    ctx.agent.awaits = ctx.msg.payload.rn


def act_dissolve(ctx: Context) -> None:
    """Pass the dissolve wave to every linked agent but the sender; then leave the formation."""
    agent, sender = ctx.agent, ctx.msg.sender
    for key, other in (
        ("flood_left", agent.left_n),
        ("flood_right", agent.right_n),
        ("flood_busy", agent.busy_with),
    ):
        if other is not None and other is not sender and other.unique_id not in agent.dead:
            ctx.targets[key] = other
    ctx.out = Payload()
    ctx.ledger.dissolve(agent)


def act_give_up(ctx: Context) -> None:
    """A newcomer stops negotiating: it will meet the formation again."""
    ctx.ledger.dissolve(ctx.agent)


def act_take_over(ctx: Context) -> None:
    """Take the gone leader's role: link to its other first follower, count both sides anew."""
    agent, pay = ctx.agent, ctx.msg.payload
    inward = agent.inward_side
    other = pay.ln if inward == LEFT else pay.rn
    outward = agent.neighbour(agent.outward_side)
    agent.set_neighbour(inward, other)
    ctx.targets["crown"] = other
    ctx.targets["close"] = outward
    ctx.payload_for["crown"] = Payload()
    ctx.payload_for["close"] = Payload(c=0, fits=_slot(agent), formation=agent.F)
    agent.census = {}
    for side in (LEFT, RIGHT):
        first = agent.neighbour(side)
        if first is not None:
            agent.census[side] = None
            ctx.targets["census_" + side] = first
            ctx.payload_for["census_" + side] = Payload(
                c=0, side=side, address=agent, epoch=agent.epoch + 1
            )
    agent.epoch += 1
    set_counts(agent, 0)
    ctx.ledger.note_takeover(agent)


def act_epoch(ctx: Context) -> None:
    """A new leader's census or Crown passes: joins here from now on are counted by waves."""
    ctx.agent.epoch = max(ctx.agent.epoch, ctx.msg.payload.epoch)


def act_census_end(ctx: Context) -> None:
    """The end of a side: answer the census straight to the new leader."""
    ctx.targets["taker"] = ctx.msg.payload.address


def act_tally(ctx: Context) -> None:
    """Store one side's census; with both in, set the counters from the true sides."""
    agent, pay = ctx.agent, ctx.msg.payload
    agent.census[pay.side] = pay.c
    if any(v is None for v in agent.census.values()):
        return
    left, right = agent.census.get(LEFT, 0), agent.census.get(RIGHT, 0)
    agent.census = {}
    # joins placed after the census passed their member were counted meanwhile: add them
    if agent.F is Formation.COLUMN:
        since = 1 if agent.B is Balance.SEMI_BALANCED else 0
        set_counts(agent, (left + right + since) % 2)
    else:
        set_counts(agent, left - right + agent.left_count - agent.right_count)


#: Actions that never write the outgoing payload (they may read it): a row made of these alone
#: sends on the payload it received instead of a copy (tests/test_message_path.py checks it).
KEEPS_PAYLOAD = frozenset(
    {"F", "F2", "FA", "WA", "MR", "ML", "MRB", "MLB", "MCB", "LNSA", "RNSA", "LNLN", "RNRN"}
)

ACTIONS: dict[str, Callable[[Context], None]] = {
    "F": act_f,
    "F2": act_f2,
    "FA": act_fa,
    "WA": act_wa,
    "MR": act_mr,
    "ML": act_ml,
    "MRB": act_mrb,
    "MLB": act_mlb,
    "MCB": act_mcb,
    "MR:place": act_mr_place,
    "ML:place": act_ml_place,
    "A++": act_a_inc,
    "C++": act_c_inc,
    "A+even": act_a_if_even,
    "B+odd": act_b_if_odd,
    "B:=i": act_b_from_index,
    "A:=C": act_a_from_counter,
    "A:=C-B": act_a_from_counter_minus_b,
    "Sbfd": _setter(a=1.0),
    "SRW0": _setter(a=0.0),
    "SRMD": _setter(b=1.0),
    "SRC1": _setter(c=1),
    "SRFD": _setter(a=1.0),
    "LNSA": act_lnsa,
    "RNSA": act_rnsa,
    "LNLN": act_lnln,
    "RNRN": act_rnrn,
    "B": act_broadcast,
    "ANSWER_INFO": act_answer_info,
    "COMMIT:sender": act_commit_sender,
    "COMMIT:newcomer": act_commit_newcomer,
    "BUSY": act_busy,
    "ADOPT": act_adopt,
    "JOINED": act_joined,
    "DEFER": act_defer,
    "FIRST": act_first,
    "COUNT": act_count,
    "JUMPED": act_jumped,
    "HANDOVER": act_handover,
    "TAKE_LEAD": act_take_lead,
    "START_HOLD": act_start_hold,
    "HOLD": act_hold,
    "CROSS": act_cross,
    "SWITCH_CAUSE": act_switch_cause,
    "RELEASE": act_release,
    "HELD_SIDE": act_held_side,
    "END_SWITCH": act_end_switch,
    "ZIP:leader": act_zip_leader,
    "ZIP": act_zip,
    "UNZIP:leader": act_unzip_leader,
    "UNZIP": act_unzip,
    "LINK": act_link,
    "DEPART": act_depart,
    "DISCOUNT": act_discount,
    "BRIDGE": act_bridge,
    "LOST": act_lost,
    "SHIFT_IN": act_shift_in,
    "LINK_IN": act_link_in,
    "TAKE_OVER": act_take_over,
    "CENSUS_END": act_census_end,
    "TALLY": act_tally,
    "EPOCH": act_epoch,
    "AWAIT:inner": act_await_inner,
    "AWAIT:right": act_await_right,
    "DISSOLVE": act_dissolve,
    "GIVE_UP": act_give_up,
}


# --- guard predicates ---------------------------------------------------------------------
Predicate = Callable[["FormationAgent", Message], bool]


PREDICATES: dict[str, Predicate] = {
    "ready": lambda agent, msg: agent.ready,
    "busy": lambda agent, msg: agent.busy_with is not None,
    "pending": lambda agent, msg: agent.pending_side is not None,
    "held": lambda agent, msg: agent.held,
    "switching": lambda agent, msg: agent.switching,
    "awaiting": lambda agent, msg: any(v > 0 for v in agent.awaiting.values()),
    "has_order": lambda agent, msg: bool(agent.orders),
    "has_join_nb": lambda agent, msg: agent.neighbour(agent.join_side) is not None,
    "has_outward": lambda agent, msg: agent.neighbour(agent.outward_side) is not None,
    "from_join_nb": lambda agent, msg: (
        msg.sender is not None and msg.sender is agent.neighbour(agent.join_side)
    ),
    "sender_is_left": lambda agent, msg: msg.sender is agent.left_n,
    "sender_is_right": lambda agent, msg: msg.sender is agent.right_n,
    "counted": lambda agent, msg: msg.payload.counted,
    "first": lambda agent, msg: msg.payload.first,
    "target_wedge": lambda agent, msg: agent.switch_target is Formation.WEDGE,
    "target_line": lambda agent, msg: agent.switch_target is Formation.LINE,
    "target_column": lambda agent, msg: agent.switch_target is Formation.COLUMN,
    "gone_is_neighbour": lambda agent, msg: agent.side_of(msg.sender) is not None,
    "gone_outward": lambda agent, msg: agent.side_of(msg.sender) == agent.outward_side,
    "gone_inward": lambda agent, msg: agent.side_of(msg.sender) == agent.inward_side,
    "gone_had_right": lambda agent, msg: msg.payload.rn is not None,
    "from_leader": lambda agent, msg: msg.payload.c == 0,
    "concerns_gone": lambda agent, msg: (
        agent.side_of(msg.sender) is not None
        or agent.pending_side is not None  # its Link may have been due from the gone one
        or agent.busy_with is msg.sender
        or agent.awaits is msg.sender
    ),
    "clean_gone": lambda agent, msg: (
        agent.steady
        and agent.awaits is None
        and msg.payload.clean
        and msg.sender is not None
        and msg.sender.unique_id not in agent.lost_to
    ),
    "clean_leave": lambda agent, msg: agent.steady and msg.payload.clean,
    "close_fits": lambda agent, msg: (
        agent.steady
        and agent.awaits in (None, msg.sender)
        and agent.neighbour(agent.inward_side) is not None
        and agent.neighbour(agent.inward_side).unique_id not in agent.lost_to
        and fits_behind(agent, msg.payload)
    ),
    "crown_fits": lambda agent, msg: (
        agent.steady
        and agent.awaits is msg.sender
        and agent.neighbour(agent.inward_side) is not None
        and agent.neighbour(agent.inward_side).unique_id not in agent.lost_to
    ),
}
