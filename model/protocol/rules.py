"""The controller's rules as data: one row per firing label of Tables 3.2-3.4, plus added rows.

Each row reads like the thesis's tables: the input signal, a guard on the state variables
(``when``) and on the message or bookkeeping (``conds``, ``!`` negates), the actions in the
vocabulary of Table 3.1 (run in order, see ``model.protocol.actions``), the state updates,
and the output signals with where they go. Labels starting with ``x`` are rows this model adds;
``docs/protocol.md`` gives the reason for each. The dispatcher (``model.protocol.controller``)
fires the first row whose signal and guard match, so the deferral rows at the top take
precedence.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from model.protocol.state import Alignment as A
from model.protocol.state import Balance as B
from model.protocol.state import Formation as F
from model.protocol.state import NeighbourRole as RN
from model.protocol.state import Role as R
from model.protocol.state import Signal as S
from model.protocol.state import Status as SF

FOLLOWER_RIGHT = {"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.RIGHT}
FOLLOWER_LEFT = {"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.LEFT}
FOLLOWER = {"SF": SF.IN_FORMATION, "R": R.FOLLOWER}
LEADER = {"SF": SF.IN_FORMATION, "R": R.LEADER}
MEMBER = {"SF": SF.IN_FORMATION}
ANSWERS = frozenset({S.ANSWER_B, S.ANSWER_C, S.ANSWER_D})
ALL_MESSAGES = frozenset(S) - {S.NONE, S.SWITCH_ORDER}
GONE = frozenset({S.SILENCE, S.LEAVE})  # a neighbour fell silent, or told it is leaving
#: Mail no deferral keeps: notices and the dissolve wave act at once (section 11).
UNDEFERRED = GONE | {S.DISSOLVE, S.DEPART}
#: Heal mail that a newcomer cannot act on: it gives up and meets the formation again.
NOT_FOR_NEWCOMERS = frozenset({S.DISSOLVE, S.CLOSE, S.CROWN, S.CENSUS})
FLOOD = ((S.DISSOLVE, "flood_left"), (S.DISSOLVE, "flood_right"), (S.DISSOLVE, "flood_busy"))


@dataclass(frozen=True, kw_only=True)
class Rule:
    """One row of the rule table."""

    label: str
    signal: S | frozenset[S]
    when: dict = field(default_factory=dict)
    conds: tuple[str, ...] = ()
    actions: tuple[str, ...] = ()
    updates: dict = field(default_factory=dict)
    outputs: tuple[tuple[S, str], ...] = ()
    source: str = ""

    @property
    def signals(self) -> frozenset[S]:
        """The input signals this row reacts to."""
        return self.signal if isinstance(self.signal, frozenset) else frozenset({self.signal})


# fmt: off
TABLE: tuple[Rule, ...] = (
    # --- Deferral: mail that must wait (added; docs/protocol.md "Concurrency control") ----
    Rule(label="x1", signal=ALL_MESSAGES - ANSWERS - {S.DISCOVERED} - UNDEFERRED
         - NOT_FOR_NEWCOMERS, when={"SF": SF.FREE},
         actions=("DEFER",),
         source="added: a newcomer keeps mail that reaches it before its place is settled"),
    Rule(label="x2", signal=ALL_MESSAGES - {S.LINK} - UNDEFERRED, when=MEMBER, conds=("pending",),
         actions=("DEFER",),
         source="added: a member leaving a column waits for its new outer neighbour's address"),
    Rule(label="x3", signal=ALL_MESSAGES - {S.SPLIT_ACK} - UNDEFERRED, when=MEMBER,
         conds=("busy", "!from_join_nb"), actions=("DEFER",),
         source="added: a member splicing a newcomer in holds mail from its inner side"),
    Rule(label="x4", signal=S.REQUEST_INFO, when=MEMBER, conds=("held",), actions=("DEFER",),
         source="added: joins wait while a switch is being prepared"),
    # --- Table 3.2: integrating a new agent ---------------------------------------------
    Rule(label="b", signal=S.DISCOVERED, when={"SF": SF.FREE}, actions=("B",),
         outputs=((S.REQUEST_INFO, "met"),), source="Table 3.2 b"),
    Rule(label="c", signal=S.REQUEST_INFO, when=LEADER, conds=("!has_join_nb",),
         actions=("ANSWER_INFO", "COMMIT:sender"), outputs=((S.ANSWER_B, "sender"),),
         source="Table 3.2 c (SA)"),
    Rule(label="d", signal=S.REQUEST_INFO, when=FOLLOWER_RIGHT, conds=("!has_join_nb",),
         actions=("ANSWER_INFO", "COMMIT:sender"), outputs=((S.ANSWER_C, "sender"),),
         source="Table 3.2 d (SA)"),
    Rule(label="e", signal=S.REQUEST_INFO, when=FOLLOWER_LEFT, conds=("!has_join_nb",),
         actions=("ANSWER_INFO", "COMMIT:sender"), outputs=((S.ANSWER_D, "sender"),),
         source="Table 3.2 e (SA)"),
    Rule(label="x5", signal=S.REQUEST_INFO, when=MEMBER, conds=("has_join_nb",),
         actions=("BUSY",), outputs=((S.SPLIT, "join_side"),),
         source="added: before answering, flush the link the newcomer will split"),
    Rule(label="x6", signal=S.SPLIT, when=MEMBER, actions=("ADOPT",), updates={"RN": RN.FOLLOWER},
         outputs=((S.SPLIT_ACK, "sender"),),
         source="added: the outer neighbour takes the newcomer as its inner neighbour"),
    Rule(label="c'", signal=S.SPLIT_ACK, when=LEADER, actions=("ANSWER_INFO", "COMMIT:newcomer"),
         outputs=((S.ANSWER_B, "newcomer"),), source="Table 3.2 c, after the split"),
    Rule(label="d'", signal=S.SPLIT_ACK, when=FOLLOWER_RIGHT,
         actions=("ANSWER_INFO", "COMMIT:newcomer"), outputs=((S.ANSWER_C, "newcomer"),),
         source="Table 3.2 d, after the split"),
    Rule(label="e'", signal=S.SPLIT_ACK, when=FOLLOWER_LEFT,
         actions=("ANSWER_INFO", "COMMIT:newcomer"), outputs=((S.ANSWER_D, "newcomer"),),
         source="Table 3.2 e, after the split"),
    Rule(label="f", signal=S.ANSWER_B, when={"SF": SF.FREE},
         actions=("LNSA", "RNRN", "MR:place", "JOINED", "FIRST"),
         updates={"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.RIGHT, "RN": RN.LEADER},
         outputs=((S.L_FORWARD, "left"), (S.R_MOVE, "right")), source="Table 3.2 f"),
    Rule(label="g", signal=S.ANSWER_C, when={"SF": SF.FREE},
         actions=("LNSA", "RNRN", "MR:place", "JOINED", "FIRST"),
         updates={"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.RIGHT, "RN": RN.FOLLOWER},
         outputs=((S.L_FORWARD, "left"), (S.R_MOVE, "right")), source="Table 3.2 g"),
    Rule(label="h", signal=S.ANSWER_D, when={"SF": SF.FREE},
         actions=("RNSA", "LNLN", "ML:place", "JOINED", "FIRST"),
         updates={"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.LEFT, "RN": RN.FOLLOWER},
         outputs=((S.R_FORWARD, "right"), (S.L_MOVE, "left")), source="Table 3.2 h"),
    Rule(label="q", signal=S.L_FORWARD, when=FOLLOWER_RIGHT, conds=("first",),
         actions=("F", "RNSA"), outputs=((S.L_FORWARD, "left"),),
         source="Table 3.2 q (the member met stores the newcomer as right neighbour)"),
    Rule(label="i", signal=S.L_FORWARD, when=FOLLOWER_RIGHT, actions=("F", "RNSA"),
         outputs=((S.L_FORWARD, "left"),), source="Table 3.2 i (right follower)"),
    Rule(label="j", signal=S.L_FORWARD, when=LEADER, conds=("!counted",),
         actions=("F", "RNSA", "COUNT", "CROSS"),
         outputs=((S.L_FORWARD, "left"), (S.HOLD, "rehold")),
         source="Table 3.2 j (leader counts a right join)"),
    Rule(label="o", signal=S.L_FORWARD, when=FOLLOWER_LEFT, conds=("counted",), actions=("F",),
         outputs=((S.L_FORWARD, "left"),), source="Table 3.2 o (left follower)"),
    Rule(label="x7", signal=S.L_FORWARD, when=FOLLOWER_LEFT, conds=("!counted",),
         actions=("F", "JUMPED"), outputs=((S.L_FORWARD, "left"), (S.COUNT, "inward")),
         source="added: the leader role moved past this wave; send its count inwards"),
    Rule(label="q", signal=S.R_FORWARD, when=FOLLOWER_LEFT, conds=("first",),
         actions=("F", "LNSA"), outputs=((S.R_FORWARD, "right"),),
         source="Table 3.2 q (the member met stores the newcomer as left neighbour)"),
    Rule(label="l", signal=S.R_FORWARD, when=FOLLOWER_LEFT, actions=("F", "LNSA"),
         outputs=((S.R_FORWARD, "right"),), source="Table 3.2 l (left follower)"),
    Rule(label="m", signal=S.R_FORWARD, when=LEADER, conds=("!counted",),
         actions=("F", "LNSA", "COUNT", "CROSS"),
         outputs=((S.R_FORWARD, "right"), (S.HOLD, "rehold")),
         source="Table 3.2 m (leader counts a left join)"),
    Rule(label="p", signal=S.R_FORWARD, when=FOLLOWER_RIGHT, conds=("counted",), actions=("F",),
         outputs=((S.R_FORWARD, "right"),), source="Table 3.2 p (right follower)"),
    Rule(label="x8", signal=S.R_FORWARD, when=FOLLOWER_RIGHT, conds=("!counted",),
         actions=("F", "JUMPED"), outputs=((S.R_FORWARD, "right"), (S.COUNT, "inward")),
         source="added: the leader role moved past this wave; send its count inwards"),
    Rule(label="s", signal=S.R_MOVE, when=FOLLOWER_RIGHT, actions=("MR", "LNSA"),
         outputs=((S.R_MOVE, "right"),), source="Table 3.2 s"),
    Rule(label="t", signal=S.L_MOVE, when=FOLLOWER_LEFT, actions=("ML", "RNSA"),
         outputs=((S.L_MOVE, "left"),), source="Table 3.2 t"),
    Rule(label="x9", signal=S.COUNT, when=LEADER, actions=("COUNT",),
         source="added: a late count reaches the leader"),
    Rule(label="x10", signal=S.COUNT, when=FOLLOWER, outputs=((S.COUNT, "inward"),),
         source="added: a late count travels towards the leader"),
    # --- Switch instruction (added): taken before any balance, which waits for the switch ---
    Rule(label="x11", signal=S.NONE, when=LEADER, conds=("has_order", "ready", "!switching"),
         actions=("START_HOLD",), outputs=((S.HOLD, "left"), (S.HOLD, "right")),
         source="added: the leader receives a switch instruction and holds the formation"),
    # --- Table 3.3: balancing and updating the leader role ------------------------------
    Rule(label="k", signal=S.NONE,
         when={**LEADER, "B": B.RIGHT_UNBALANCED, "F": frozenset({F.LINE, F.WEDGE})},
         conds=("ready", "!switching"), actions=("HANDOVER",),
         updates={"R": R.FOLLOWER, "A": A.LEFT, "RN": RN.LEADER},
         outputs=((S.R_BALANCE, "right"),), source="Table 3.3 k"),
    Rule(label="n", signal=S.NONE,
         when={**LEADER, "B": B.LEFT_UNBALANCED, "F": frozenset({F.LINE, F.WEDGE})},
         conds=("ready", "!switching"), actions=("HANDOVER",),
         updates={"R": R.FOLLOWER, "A": A.RIGHT, "RN": RN.LEADER},
         outputs=((S.L_BALANCE, "left"),), source="Table 3.3 n"),
    Rule(label="v", signal=S.R_BALANCE, when={**FOLLOWER_RIGHT, "RN": RN.FOLLOWER, "F": F.WEDGE},
         actions=("F2",), outputs=((S.R_BALANCE, "right"),), source="Table 3.3 v"),
    Rule(label="u", signal=S.R_BALANCE, when={**FOLLOWER_RIGHT, "RN": RN.LEADER, "F": F.WEDGE},
         actions=("F2", "TAKE_LEAD"), updates={"R": R.LEADER},
         outputs=((S.R_BALANCE, "right"), (S.LR_UPDATE, "both")), source="Table 3.3 u"),
    Rule(label="u·line", signal=S.R_BALANCE,
         when={**FOLLOWER_RIGHT, "RN": RN.LEADER, "F": F.LINE}, actions=("TAKE_LEAD",),
         updates={"R": R.LEADER}, outputs=((S.LR_UPDATE, "both"),),
         source="Table 3.3 u, line: roles only (section 3.2.1)"),
    Rule(label="x", signal=S.L_BALANCE, when={**FOLLOWER_LEFT, "RN": RN.FOLLOWER, "F": F.WEDGE},
         actions=("F2",), outputs=((S.L_BALANCE, "left"),), source="Table 3.3 x"),
    Rule(label="w", signal=S.L_BALANCE, when={**FOLLOWER_LEFT, "RN": RN.LEADER, "F": F.WEDGE},
         actions=("F2", "TAKE_LEAD"), updates={"R": R.LEADER},
         outputs=((S.L_BALANCE, "left"), (S.LR_UPDATE, "both")), source="Table 3.3 w"),
    Rule(label="w·line", signal=S.L_BALANCE, when={**FOLLOWER_LEFT, "RN": RN.LEADER, "F": F.LINE},
         actions=("TAKE_LEAD",), updates={"R": R.LEADER}, outputs=((S.LR_UPDATE, "both"),),
         source="Table 3.3 w, line: roles only (section 3.2.1)"),
    Rule(label="y", signal=S.LR_UPDATE, when=FOLLOWER, conds=("sender_is_left",),
         updates={"RN": RN.LEADER}, outputs=((S.UPDATE, "right"),), source="Table 3.3 y"),
    Rule(label="z", signal=S.LR_UPDATE, when=FOLLOWER, conds=("sender_is_right",),
         updates={"RN": RN.LEADER}, outputs=((S.UPDATE, "left"),), source="Table 3.3 z"),
    Rule(label="r", signal=S.UPDATE, when=FOLLOWER, updates={"RN": RN.FOLLOWER},
         source="Table 3.3 r"),
    # --- Switching, preparation (added): hold joins, drain the waves in flight -------------
    Rule(label="x12", signal=S.HOLD, when=FOLLOWER, conds=("has_outward",), actions=("HOLD",),
         outputs=((S.HOLD, "outward"),), source="added: hold joins, pass the hold outwards"),
    Rule(label="x13", signal=S.HOLD, when=FOLLOWER, conds=("!has_outward",), actions=("HOLD",),
         outputs=((S.HELD, "inward"),),
         source="added: the last member answers that its side is held"),
    Rule(label="x14", signal=S.HELD, when=FOLLOWER, outputs=((S.HELD, "inward"),),
         source="added: the answer travels back to the leader"),
    Rule(label="x15", signal=S.HELD, when=LEADER, actions=("HELD_SIDE",),
         source="added: one side is quiet"),
    Rule(label="x16", signal=S.NONE, when=LEADER,
         conds=("switching", "!awaiting", "target_wedge"), actions=("SWITCH_CAUSE",),
         outputs=((S.W_SWITCH, "self"),), source="added: both sides quiet; start W-Switch"),
    Rule(label="x17", signal=S.NONE, when=LEADER,
         conds=("switching", "!awaiting", "target_column"), actions=("SWITCH_CAUSE",),
         outputs=((S.C_SWITCH, "self"),), source="added: both sides quiet; start C-Switch"),
    Rule(label="x18", signal=S.NONE, when=LEADER, conds=("switching", "!awaiting", "target_line"),
         actions=("SWITCH_CAUSE",), outputs=((S.L_SWITCH, "self"),),
         source="added: both sides quiet; start L-Switch"),
    # --- Table 3.4: switching between formations ------------------------------------------
    Rule(label="a1", signal=S.W_SWITCH, when={**LEADER, "F": F.LINE},
         actions=("Sbfd", "END_SWITCH"), updates={"F": F.WEDGE},
         outputs=((S.W_SWITCH, "both"),), source="Table 3.4 a1: line to wedge"),
    Rule(label="a2", signal=S.W_SWITCH, when={**LEADER, "F": F.COLUMN},
         actions=("SRW0", "SRMD", "SRC1", "UNZIP:leader", "END_SWITCH"),
         updates={"F": F.WEDGE}, outputs=((S.W_SWITCH, "next"),),
         source="Table 3.4 a2: column to wedge"),
    Rule(label="a3", signal=S.W_SWITCH, when={**FOLLOWER_RIGHT, "F": F.LINE},
         actions=("WA", "A++", "RELEASE"), updates={"F": F.WEDGE},
         outputs=((S.W_SWITCH, "right"),), source="Table 3.4 a3"),
    Rule(label="a4", signal=S.W_SWITCH, when={**FOLLOWER, "F": F.COLUMN},
         actions=("FA", "MCB", "UNZIP", "RELEASE", "C++", "A+even", "B+odd"),
         updates={"F": F.WEDGE},
         outputs=((S.W_SWITCH, "next"), (S.LINK, "two_ahead"), (S.LINK, "tail")),
         source="Table 3.4 a4 (forward A; A and B grown on alternate hops, section 3.2.2)"),
    Rule(label="a5", signal=S.W_SWITCH, when={**FOLLOWER_LEFT, "F": F.LINE},
         actions=("WA", "A++", "RELEASE"), updates={"F": F.WEDGE},
         outputs=((S.W_SWITCH, "left"),), source="Table 3.4 a5"),
    Rule(label="a6", signal=S.C_SWITCH, when={**LEADER, "F": F.LINE},
         actions=("ZIP:leader", "END_SWITCH"), updates={"F": F.COLUMN},
         outputs=((S.C_SWITCH, "next"),), source="Table 3.4 a6: line to column"),
    Rule(label="a7", signal=S.C_SWITCH, when={**LEADER, "F": F.WEDGE},
         actions=("ZIP:leader", "END_SWITCH"), updates={"F": F.COLUMN},
         outputs=((S.C_SWITCH, "next"),), source="Table 3.4 a7: wedge to column"),
    Rule(label="a8", signal=S.C_SWITCH, when={**FOLLOWER_RIGHT, "F": F.LINE},
         actions=("B:=i", "A:=C", "WA", "MLB", "ZIP", "RELEASE", "C++"),
         updates={"F": F.COLUMN}, outputs=((S.C_SWITCH, "next"),),
         source="Table 3.4 a8 (A+2, B++ per hop)"),
    Rule(label="a9", signal=S.C_SWITCH, when={**FOLLOWER_RIGHT, "F": F.WEDGE},
         actions=("B:=i", "A:=C-B", "WA", "MLB", "ZIP", "RELEASE", "C++"),
         updates={"F": F.COLUMN}, outputs=((S.C_SWITCH, "next"),),
         source="Table 3.4 a9 (A++, B++ per hop)"),
    Rule(label="b1", signal=S.C_SWITCH, when={**FOLLOWER_LEFT, "F": F.LINE},
         actions=("B:=i", "A:=C", "WA", "MRB", "ZIP", "RELEASE", "C++"),
         updates={"F": F.COLUMN}, outputs=((S.C_SWITCH, "next"),),
         source="Table 3.4 b1 (A+2, B++ per hop)"),
    Rule(label="b2", signal=S.C_SWITCH, when={**FOLLOWER_LEFT, "F": F.WEDGE},
         actions=("B:=i", "A:=C-B", "WA", "MRB", "ZIP", "RELEASE", "C++"),
         updates={"F": F.COLUMN}, outputs=((S.C_SWITCH, "next"),),
         source="Table 3.4 b2 (A++, B++ per hop)"),
    Rule(label="b3", signal=S.L_SWITCH, when={**LEADER, "F": F.WEDGE},
         actions=("Sbfd", "END_SWITCH"), updates={"F": F.LINE},
         outputs=((S.L_SWITCH, "both"),), source="Table 3.4 b3: wedge to line"),
    Rule(label="b4", signal=S.L_SWITCH, when={**LEADER, "F": F.COLUMN},
         actions=("SRFD", "SRMD", "SRC1", "UNZIP:leader", "END_SWITCH"),
         updates={"F": F.LINE}, outputs=((S.L_SWITCH, "next"),),
         source="Table 3.4 b4: column to line"),
    Rule(label="b5", signal=S.L_SWITCH, when={**FOLLOWER_RIGHT, "F": F.WEDGE},
         actions=("FA", "A++", "RELEASE"), updates={"F": F.LINE},
         outputs=((S.L_SWITCH, "right"),), source="Table 3.4 b5"),
    Rule(label="b6", signal=S.L_SWITCH, when={**FOLLOWER, "F": F.COLUMN},
         actions=("FA", "MCB", "UNZIP", "RELEASE", "C++", "A++", "B+odd"),
         updates={"F": F.LINE},
         outputs=((S.L_SWITCH, "next"), (S.LINK, "two_ahead"), (S.LINK, "tail")),
         source="Table 3.4 b6"),
    Rule(label="b7", signal=S.L_SWITCH, when={**FOLLOWER_LEFT, "F": F.WEDGE},
         actions=("FA", "A++", "RELEASE"), updates={"F": F.LINE},
         outputs=((S.L_SWITCH, "left"),), source="Table 3.4 b7"),
    Rule(label="x19", signal=S.LINK, when=MEMBER, conds=("pending",), actions=("LINK",),
         source="added: leaving a column, learn the new outer neighbour's address"),
    # --- Failures, graceful leave and heal (added; docs/protocol.md section 11) -----------
    # --- Faults at any moment (added; docs/protocol.md section 11): where the local heal
    # cannot be trusted, the survivors dissolve and meet the formation again ----------------
    Rule(label="x36", signal=GONE | NOT_FOR_NEWCOMERS, when={"SF": SF.FREE}, actions=("GIVE_UP",),
         source="added: a newcomer whose member fell silent or dissolved gives up and rejoins"),
    Rule(label="x37", signal=GONE, when=MEMBER, conds=("concerns_gone", "!clean_gone"),
         actions=("DISSOLVE",), outputs=FLOOD,
         source="added: a member gone mid-operation (or mail lost to it): dissolve the piece"),
    Rule(label="x38", signal=S.DISSOLVE, when=MEMBER, actions=("DISSOLVE",), outputs=FLOOD,
         source="added: pass the dissolve wave on, then become a free agent that rejoins"),
    Rule(label="x39", signal=S.DEPART, when=MEMBER, conds=("!clean_leave",),
         actions=("DISSOLVE",), outputs=FLOOD,
         source="added: a member leaving mid-operation dissolves its piece as it goes"),
    Rule(label="x40", signal=S.CLOSE, when=FOLLOWER, conds=("!close_fits",),
         actions=("DISSOLVE",), outputs=FLOOD,
         source="added: a Close that does not fit this member's state or slot dissolves"),
    Rule(label="x41", signal=S.CROWN, when=FOLLOWER, conds=("!crown_fits",),
         actions=("DISSOLVE",), outputs=FLOOD,
         source="added: a Crown this member does not await dissolves it"),
    Rule(label="x20", signal=S.DEPART, when=MEMBER, actions=("DEPART",), updates={"SF": SF.FREE},
         outputs=((S.LEAVE, "was_left"), (S.LEAVE, "was_right")),
         source="added: a member leaves gracefully and tells both neighbours who is beyond it"),
    Rule(label="x21", signal=GONE, when=MEMBER, conds=("!gone_is_neighbour",),
         source="added: notice of a member that is no longer a neighbour: nothing to heal"),
    Rule(label="x22", signal=GONE, when=LEADER, actions=("DISCOUNT", "BRIDGE"),
         outputs=((S.CLOSE, "bridge"),),
         source="added: the leader lost a first follower: relink past it, count, close the gap"),
    Rule(label="x23", signal=GONE, when=FOLLOWER, conds=("gone_outward",),
         actions=("BRIDGE", "LOST"), outputs=((S.CLOSE, "bridge"), (S.LOST, "inward")),
         source="added: the outer neighbour is gone: relink past it, close the gap, tell leader"),
    Rule(label="x24", signal=GONE, when={**FOLLOWER, "RN": RN.FOLLOWER}, conds=("gone_inward",),
         actions=("AWAIT:inner",),
         source="added: the inner neighbour is gone: the member ahead of the gap heals it"),
    Rule(label="x25", signal=GONE, when={**FOLLOWER_RIGHT, "RN": RN.LEADER},
         actions=("SHIFT_IN", "TAKE_OVER"), updates={"R": R.LEADER},
         outputs=((S.CROWN, "crown"), (S.CLOSE, "close"), (S.CENSUS, "census_left"),
                  (S.CENSUS, "census_right")),
         source="added: the leader is gone: its right follower takes its slot and role"),
    Rule(label="x26", signal=GONE, when={**FOLLOWER_LEFT, "RN": RN.LEADER},
         conds=("!gone_had_right",), actions=("SHIFT_IN", "TAKE_OVER"),
         updates={"R": R.LEADER},
         outputs=((S.CROWN, "crown"), (S.CLOSE, "close"), (S.CENSUS, "census_left"),
                  (S.CENSUS, "census_right")),
         source=(
             "added: the leader is gone and had no right follower: its left follower takes over"
         )),
    Rule(label="x27", signal=GONE, when={**FOLLOWER_LEFT, "RN": RN.LEADER},
         conds=("gone_had_right",), actions=("AWAIT:right",),
         source="added: the leader is gone: its left follower waits for the right one's Crown"),
    Rule(label="x28", signal=S.CROWN, when=FOLLOWER, actions=("LINK_IN",),
         updates={"RN": RN.LEADER},
         source="added: the other first follower links to the new leader"),
    Rule(label="x29", signal=S.CLOSE, when=FOLLOWER, conds=("from_leader",),
         actions=("SHIFT_IN", "LINK_IN", "C++"), updates={"RN": RN.LEADER},
         outputs=((S.CLOSE, "outward"),),
         source="added: close the gap behind the leader: shift one slot in, relink, pass on"),
    Rule(label="x30", signal=S.CLOSE, when=FOLLOWER, conds=("!from_leader",),
         actions=("SHIFT_IN", "LINK_IN", "C++"), outputs=((S.CLOSE, "outward"),),
         source="added: close the gap: shift one slot inwards, relink, pass on"),
    Rule(label="x31", signal=S.LOST, when=FOLLOWER, outputs=((S.LOST, "inward"),),
         source="added: a lost member's count travels towards the leader"),
    Rule(label="x32", signal=S.LOST, when=LEADER, actions=("DISCOUNT",),
         source="added: the leader discounts a lost member (a balance follows if needed)"),
    Rule(label="x33", signal=S.CENSUS, when=FOLLOWER, conds=("has_outward",),
         actions=("C++", "EPOCH"),
         outputs=((S.CENSUS, "outward"),),
         source="added: a new leader's census counts the members of one side"),
    Rule(label="x34", signal=S.CENSUS, when=FOLLOWER, conds=("!has_outward",),
         actions=("C++", "EPOCH", "CENSUS_END"), outputs=((S.CENSUS_REPLY, "taker"),),
         source="added: the end member answers the census to the new leader"),
    Rule(label="x35", signal=S.CENSUS_REPLY, when=LEADER, actions=("TALLY",),
         source="added: the new leader learns a side's count (a balance follows if needed)"),
)
# fmt: on


def rows_for(signal: S) -> tuple[Rule, ...]:
    """The rows that react to a signal, in table order."""
    return _BY_SIGNAL.get(signal, ())


_BY_SIGNAL: dict[S, tuple[Rule, ...]] = {
    sig: tuple(rule for rule in TABLE if sig in rule.signals) for sig in S
}
