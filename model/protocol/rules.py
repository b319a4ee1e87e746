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


@dataclass(frozen=True)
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
    Rule("x1", ALL_MESSAGES - ANSWERS - {S.DISCOVERED}, {"SF": SF.FREE}, (), ("DEFER",),
         source="added: a newcomer keeps mail that reaches it before its place is settled"),
    Rule("x2", ALL_MESSAGES - {S.LINK}, MEMBER, ("pending",), ("DEFER",),
         source="added: a member leaving a column waits for its new outer neighbour's address"),
    Rule("x3", ALL_MESSAGES - {S.SPLIT_ACK}, MEMBER, ("busy", "!from_join_nb"), ("DEFER",),
         source="added: a member splicing a newcomer in holds mail from its inner side"),
    Rule("x4", S.REQUEST_INFO, MEMBER, ("held",), ("DEFER",),
         source="added: joins wait while a switch is being prepared"),
    # --- Table 3.2: integrating a new agent ---------------------------------------------
    Rule("b", S.DISCOVERED, {"SF": SF.FREE}, (), ("B",),
         outputs=((S.REQUEST_INFO, "met"),), source="Table 3.2 b"),
    Rule("c", S.REQUEST_INFO, LEADER, ("!has_join_nb",), ("ANSWER_INFO", "COMMIT:sender"),
         outputs=((S.ANSWER_B, "sender"),), source="Table 3.2 c (SA)"),
    Rule("d", S.REQUEST_INFO, FOLLOWER_RIGHT, ("!has_join_nb",), ("ANSWER_INFO", "COMMIT:sender"),
         outputs=((S.ANSWER_C, "sender"),), source="Table 3.2 d (SA)"),
    Rule("e", S.REQUEST_INFO, FOLLOWER_LEFT, ("!has_join_nb",), ("ANSWER_INFO", "COMMIT:sender"),
         outputs=((S.ANSWER_D, "sender"),), source="Table 3.2 e (SA)"),
    Rule("x5", S.REQUEST_INFO, MEMBER, ("has_join_nb",), ("BUSY",),
         outputs=((S.SPLIT, "join_side"),),
         source="added: before answering, flush the link the newcomer will split"),
    Rule("x6", S.SPLIT, MEMBER, (), ("ADOPT",), {"RN": RN.FOLLOWER},
         outputs=((S.SPLIT_ACK, "sender"),),
         source="added: the outer neighbour takes the newcomer as its inner neighbour"),
    Rule("c'", S.SPLIT_ACK, LEADER, (), ("ANSWER_INFO", "COMMIT:newcomer"),
         outputs=((S.ANSWER_B, "newcomer"),), source="Table 3.2 c, after the split"),
    Rule("d'", S.SPLIT_ACK, FOLLOWER_RIGHT, (), ("ANSWER_INFO", "COMMIT:newcomer"),
         outputs=((S.ANSWER_C, "newcomer"),), source="Table 3.2 d, after the split"),
    Rule("e'", S.SPLIT_ACK, FOLLOWER_LEFT, (), ("ANSWER_INFO", "COMMIT:newcomer"),
         outputs=((S.ANSWER_D, "newcomer"),), source="Table 3.2 e, after the split"),
    Rule("f", S.ANSWER_B, {"SF": SF.FREE}, (), ("LNSA", "RNRN", "MR:place", "JOINED", "FIRST"),
         {"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.RIGHT, "RN": RN.LEADER},
         ((S.L_FORWARD, "left"), (S.R_MOVE, "right")), "Table 3.2 f"),
    Rule("g", S.ANSWER_C, {"SF": SF.FREE}, (), ("LNSA", "RNRN", "MR:place", "JOINED", "FIRST"),
         {"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.RIGHT, "RN": RN.FOLLOWER},
         ((S.L_FORWARD, "left"), (S.R_MOVE, "right")), "Table 3.2 g"),
    Rule("h", S.ANSWER_D, {"SF": SF.FREE}, (), ("RNSA", "LNLN", "ML:place", "JOINED", "FIRST"),
         {"SF": SF.IN_FORMATION, "R": R.FOLLOWER, "A": A.LEFT, "RN": RN.FOLLOWER},
         ((S.R_FORWARD, "right"), (S.L_MOVE, "left")), "Table 3.2 h"),
    Rule("q", S.L_FORWARD, FOLLOWER_RIGHT, ("first",), ("F", "RNSA"),
         outputs=((S.L_FORWARD, "left"),),
         source="Table 3.2 q (the member met stores the newcomer as right neighbour)"),
    Rule("i", S.L_FORWARD, FOLLOWER_RIGHT, (), ("F", "RNSA"),
         outputs=((S.L_FORWARD, "left"),), source="Table 3.2 i (right follower)"),
    Rule("j", S.L_FORWARD, LEADER, ("!counted",), ("F", "RNSA", "COUNT", "CROSS"),
         outputs=((S.L_FORWARD, "left"), (S.HOLD, "rehold")),
         source="Table 3.2 j (leader counts a right join)"),
    Rule("o", S.L_FORWARD, FOLLOWER_LEFT, ("counted",), ("F",),
         outputs=((S.L_FORWARD, "left"),), source="Table 3.2 o (left follower)"),
    Rule("x7", S.L_FORWARD, FOLLOWER_LEFT, ("!counted",), ("F", "JUMPED"),
         outputs=((S.L_FORWARD, "left"), (S.COUNT, "inward")),
         source="added: the leader role moved past this wave; send its count inwards"),
    Rule("q", S.R_FORWARD, FOLLOWER_LEFT, ("first",), ("F", "LNSA"),
         outputs=((S.R_FORWARD, "right"),),
         source="Table 3.2 q (the member met stores the newcomer as left neighbour)"),
    Rule("l", S.R_FORWARD, FOLLOWER_LEFT, (), ("F", "LNSA"),
         outputs=((S.R_FORWARD, "right"),), source="Table 3.2 l (left follower)"),
    Rule("m", S.R_FORWARD, LEADER, ("!counted",), ("F", "LNSA", "COUNT", "CROSS"),
         outputs=((S.R_FORWARD, "right"), (S.HOLD, "rehold")),
         source="Table 3.2 m (leader counts a left join)"),
    Rule("p", S.R_FORWARD, FOLLOWER_RIGHT, ("counted",), ("F",),
         outputs=((S.R_FORWARD, "right"),), source="Table 3.2 p (right follower)"),
    Rule("x8", S.R_FORWARD, FOLLOWER_RIGHT, ("!counted",), ("F", "JUMPED"),
         outputs=((S.R_FORWARD, "right"), (S.COUNT, "inward")),
         source="added: the leader role moved past this wave; send its count inwards"),
    Rule("s", S.R_MOVE, FOLLOWER_RIGHT, (), ("MR", "LNSA"),
         outputs=((S.R_MOVE, "right"),), source="Table 3.2 s"),
    Rule("t", S.L_MOVE, FOLLOWER_LEFT, (), ("ML", "RNSA"),
         outputs=((S.L_MOVE, "left"),), source="Table 3.2 t"),
    Rule("x9", S.COUNT, LEADER, (), ("COUNT",), source="added: a late count reaches the leader"),
    Rule("x10", S.COUNT, FOLLOWER, (), (), outputs=((S.COUNT, "inward"),),
         source="added: a late count travels towards the leader"),
    # --- Switch instruction (added): taken before any balance, which waits for the switch ---
    Rule("x11", S.NONE, LEADER, ("has_order", "ready", "!switching"), ("START_HOLD",),
         outputs=((S.HOLD, "left"), (S.HOLD, "right")),
         source="added: the leader receives a switch instruction and holds the formation"),
    # --- Table 3.3: balancing and updating the leader role ------------------------------
    Rule("k", S.NONE, {**LEADER, "B": B.RIGHT_UNBALANCED, "F": frozenset({F.LINE, F.WEDGE})},
         ("ready", "!switching"), ("HANDOVER",),
         {"R": R.FOLLOWER, "A": A.LEFT, "RN": RN.LEADER},
         ((S.R_BALANCE, "right"),), "Table 3.3 k"),
    Rule("n", S.NONE, {**LEADER, "B": B.LEFT_UNBALANCED, "F": frozenset({F.LINE, F.WEDGE})},
         ("ready", "!switching"), ("HANDOVER",),
         {"R": R.FOLLOWER, "A": A.RIGHT, "RN": RN.LEADER},
         ((S.L_BALANCE, "left"),), "Table 3.3 n"),
    Rule("v", S.R_BALANCE, {**FOLLOWER_RIGHT, "RN": RN.FOLLOWER, "F": F.WEDGE}, (), ("F2",),
         outputs=((S.R_BALANCE, "right"),), source="Table 3.3 v"),
    Rule("u", S.R_BALANCE, {**FOLLOWER_RIGHT, "RN": RN.LEADER, "F": F.WEDGE}, (),
         ("F2", "TAKE_LEAD"), {"R": R.LEADER},
         ((S.R_BALANCE, "right"), (S.LR_UPDATE, "both")), "Table 3.3 u"),
    Rule("u·line", S.R_BALANCE, {**FOLLOWER_RIGHT, "RN": RN.LEADER, "F": F.LINE}, (),
         ("TAKE_LEAD",), {"R": R.LEADER}, ((S.LR_UPDATE, "both"),),
         "Table 3.3 u, line: roles only (section 3.2.1)"),
    Rule("x", S.L_BALANCE, {**FOLLOWER_LEFT, "RN": RN.FOLLOWER, "F": F.WEDGE}, (), ("F2",),
         outputs=((S.L_BALANCE, "left"),), source="Table 3.3 x"),
    Rule("w", S.L_BALANCE, {**FOLLOWER_LEFT, "RN": RN.LEADER, "F": F.WEDGE}, (),
         ("F2", "TAKE_LEAD"), {"R": R.LEADER},
         ((S.L_BALANCE, "left"), (S.LR_UPDATE, "both")), "Table 3.3 w"),
    Rule("w·line", S.L_BALANCE, {**FOLLOWER_LEFT, "RN": RN.LEADER, "F": F.LINE}, (),
         ("TAKE_LEAD",), {"R": R.LEADER}, ((S.LR_UPDATE, "both"),),
         "Table 3.3 w, line: roles only (section 3.2.1)"),
    Rule("y", S.LR_UPDATE, FOLLOWER, ("sender_is_left",), (), {"RN": RN.LEADER},
         ((S.UPDATE, "right"),), "Table 3.3 y"),
    Rule("z", S.LR_UPDATE, FOLLOWER, ("sender_is_right",), (), {"RN": RN.LEADER},
         ((S.UPDATE, "left"),), "Table 3.3 z"),
    Rule("r", S.UPDATE, FOLLOWER, (), (), {"RN": RN.FOLLOWER}, source="Table 3.3 r"),
    # --- Switching, preparation (added): hold joins, drain the waves in flight -------------
    Rule("x12", S.HOLD, FOLLOWER, ("has_outward",), ("HOLD",), outputs=((S.HOLD, "outward"),),
         source="added: hold joins, pass the hold outwards"),
    Rule("x13", S.HOLD, FOLLOWER, ("!has_outward",), ("HOLD",), outputs=((S.HELD, "inward"),),
         source="added: the last member answers that its side is held"),
    Rule("x14", S.HELD, FOLLOWER, (), (), outputs=((S.HELD, "inward"),),
         source="added: the answer travels back to the leader"),
    Rule("x15", S.HELD, LEADER, (), ("HELD_SIDE",), source="added: one side is quiet"),
    Rule("x16", S.NONE, LEADER, ("switching", "!awaiting", "target_wedge"), ("SWITCH_CAUSE",),
         outputs=((S.W_SWITCH, "self"),), source="added: both sides quiet; start W-Switch"),
    Rule("x17", S.NONE, LEADER, ("switching", "!awaiting", "target_column"), ("SWITCH_CAUSE",),
         outputs=((S.C_SWITCH, "self"),), source="added: both sides quiet; start C-Switch"),
    Rule("x18", S.NONE, LEADER, ("switching", "!awaiting", "target_line"), ("SWITCH_CAUSE",),
         outputs=((S.L_SWITCH, "self"),), source="added: both sides quiet; start L-Switch"),
    # --- Table 3.4: switching between formations ------------------------------------------
    Rule("a1", S.W_SWITCH, {**LEADER, "F": F.LINE}, (), ("Sbfd", "END_SWITCH"),
         {"F": F.WEDGE}, ((S.W_SWITCH, "both"),), "Table 3.4 a1: line to wedge"),
    Rule("a2", S.W_SWITCH, {**LEADER, "F": F.COLUMN}, (),
         ("SRW0", "SRMD", "SRC1", "UNZIP:leader", "END_SWITCH"),
         {"F": F.WEDGE}, ((S.W_SWITCH, "next"),), "Table 3.4 a2: column to wedge"),
    Rule("a3", S.W_SWITCH, {**FOLLOWER_RIGHT, "F": F.LINE}, (), ("WA", "A++", "RELEASE"),
         {"F": F.WEDGE}, ((S.W_SWITCH, "right"),), "Table 3.4 a3"),
    Rule("a4", S.W_SWITCH, {**FOLLOWER, "F": F.COLUMN}, (),
         ("FA", "MCB", "UNZIP", "RELEASE", "C++", "A+even", "B+odd"),
         {"F": F.WEDGE}, ((S.W_SWITCH, "next"), (S.LINK, "two_ahead"), (S.LINK, "tail")),
         "Table 3.4 a4 (forward A; A and B grown on alternate hops, section 3.2.2)"),
    Rule("a5", S.W_SWITCH, {**FOLLOWER_LEFT, "F": F.LINE}, (), ("WA", "A++", "RELEASE"),
         {"F": F.WEDGE}, ((S.W_SWITCH, "left"),), "Table 3.4 a5"),
    Rule("a6", S.C_SWITCH, {**LEADER, "F": F.LINE}, (), ("ZIP:leader", "END_SWITCH"),
         {"F": F.COLUMN}, ((S.C_SWITCH, "next"),), "Table 3.4 a6: line to column"),
    Rule("a7", S.C_SWITCH, {**LEADER, "F": F.WEDGE}, (), ("ZIP:leader", "END_SWITCH"),
         {"F": F.COLUMN}, ((S.C_SWITCH, "next"),), "Table 3.4 a7: wedge to column"),
    Rule("a8", S.C_SWITCH, {**FOLLOWER_RIGHT, "F": F.LINE}, (),
         ("B:=i", "A:=C", "WA", "MLB", "ZIP", "RELEASE", "C++"),
         {"F": F.COLUMN}, ((S.C_SWITCH, "next"),), "Table 3.4 a8 (A+2, B++ per hop)"),
    Rule("a9", S.C_SWITCH, {**FOLLOWER_RIGHT, "F": F.WEDGE}, (),
         ("B:=i", "A:=C-B", "WA", "MLB", "ZIP", "RELEASE", "C++"),
         {"F": F.COLUMN}, ((S.C_SWITCH, "next"),), "Table 3.4 a9 (A++, B++ per hop)"),
    Rule("b1", S.C_SWITCH, {**FOLLOWER_LEFT, "F": F.LINE}, (),
         ("B:=i", "A:=C", "WA", "MRB", "ZIP", "RELEASE", "C++"),
         {"F": F.COLUMN}, ((S.C_SWITCH, "next"),), "Table 3.4 b1 (A+2, B++ per hop)"),
    Rule("b2", S.C_SWITCH, {**FOLLOWER_LEFT, "F": F.WEDGE}, (),
         ("B:=i", "A:=C-B", "WA", "MRB", "ZIP", "RELEASE", "C++"),
         {"F": F.COLUMN}, ((S.C_SWITCH, "next"),), "Table 3.4 b2 (A++, B++ per hop)"),
    Rule("b3", S.L_SWITCH, {**LEADER, "F": F.WEDGE}, (), ("Sbfd", "END_SWITCH"),
         {"F": F.LINE}, ((S.L_SWITCH, "both"),), "Table 3.4 b3: wedge to line"),
    Rule("b4", S.L_SWITCH, {**LEADER, "F": F.COLUMN}, (),
         ("SRFD", "SRMD", "SRC1", "UNZIP:leader", "END_SWITCH"),
         {"F": F.LINE}, ((S.L_SWITCH, "next"),), "Table 3.4 b4: column to line"),
    Rule("b5", S.L_SWITCH, {**FOLLOWER_RIGHT, "F": F.WEDGE}, (), ("FA", "A++", "RELEASE"),
         {"F": F.LINE}, ((S.L_SWITCH, "right"),), "Table 3.4 b5"),
    Rule("b6", S.L_SWITCH, {**FOLLOWER, "F": F.COLUMN}, (),
         ("FA", "MCB", "UNZIP", "RELEASE", "C++", "A++", "B+odd"),
         {"F": F.LINE}, ((S.L_SWITCH, "next"), (S.LINK, "two_ahead"), (S.LINK, "tail")),
         "Table 3.4 b6"),
    Rule("b7", S.L_SWITCH, {**FOLLOWER_LEFT, "F": F.WEDGE}, (), ("FA", "A++", "RELEASE"),
         {"F": F.LINE}, ((S.L_SWITCH, "left"),), "Table 3.4 b7"),
    Rule("x19", S.LINK, MEMBER, ("pending",), ("LINK",),
         source="added: leaving a column, learn the new outer neighbour's address"),
    # --- Failures, graceful leave and heal (added; docs/protocol.md section 11) -----------
    Rule("x20", S.DEPART, MEMBER, (), ("DEPART",), {"SF": SF.FREE},
         ((S.LEAVE, "was_left"), (S.LEAVE, "was_right")),
         source="added: a member leaves gracefully and tells both neighbours who is beyond it"),
    Rule("x21", GONE, MEMBER, ("!gone_is_neighbour",), (),
         source="added: notice of a member that is no longer a neighbour: nothing to heal"),
    Rule("x22", GONE, LEADER, (), ("DISCOUNT", "BRIDGE"), outputs=((S.CLOSE, "bridge"),),
         source="added: the leader lost a first follower: relink past it, count, close the gap"),
    Rule("x23", GONE, FOLLOWER, ("gone_outward",), ("BRIDGE", "LOST"),
         outputs=((S.CLOSE, "bridge"), (S.LOST, "inward")),
         source="added: the outer neighbour is gone: relink past it, close the gap, tell leader"),
    Rule("x24", GONE, {**FOLLOWER, "RN": RN.FOLLOWER}, ("gone_inward",), (),
         source="added: the inner neighbour is gone: the member ahead of the gap heals it"),
    Rule("x25", GONE, {**FOLLOWER_RIGHT, "RN": RN.LEADER}, (), ("SHIFT_IN", "TAKE_OVER"),
         {"R": R.LEADER},
         ((S.CROWN, "crown"), (S.CLOSE, "close"), (S.CENSUS, "census_left"),
          (S.CENSUS, "census_right")),
         "added: the leader is gone: its right follower takes its slot and role"),
    Rule("x26", GONE, {**FOLLOWER_LEFT, "RN": RN.LEADER}, ("!gone_had_right",),
         ("SHIFT_IN", "TAKE_OVER"), {"R": R.LEADER},
         ((S.CROWN, "crown"), (S.CLOSE, "close"), (S.CENSUS, "census_left"),
          (S.CENSUS, "census_right")),
         "added: the leader is gone and had no right follower: its left follower takes over"),
    Rule("x27", GONE, {**FOLLOWER_LEFT, "RN": RN.LEADER}, ("gone_had_right",), (),
         source="added: the leader is gone: its left follower waits for the right one's Crown"),
    Rule("x28", S.CROWN, FOLLOWER, (), ("LINK_IN",), {"RN": RN.LEADER},
         source="added: the other first follower links to the new leader"),
    Rule("x29", S.CLOSE, FOLLOWER, ("from_leader",), ("SHIFT_IN", "LINK_IN", "C++"),
         {"RN": RN.LEADER}, ((S.CLOSE, "outward"),),
         source="added: close the gap behind the leader: shift one slot in, relink, pass on"),
    Rule("x30", S.CLOSE, FOLLOWER, ("!from_leader",), ("SHIFT_IN", "LINK_IN", "C++"),
         outputs=((S.CLOSE, "outward"),),
         source="added: close the gap: shift one slot inwards, relink, pass on"),
    Rule("x31", S.LOST, FOLLOWER, (), (), outputs=((S.LOST, "inward"),),
         source="added: a lost member's count travels towards the leader"),
    Rule("x32", S.LOST, LEADER, (), ("DISCOUNT",),
         source="added: the leader discounts a lost member (a balance follows if needed)"),
    Rule("x33", S.CENSUS, FOLLOWER, ("has_outward",), ("C++",), outputs=((S.CENSUS, "outward"),),
         source="added: a new leader's census counts the members of one side"),
    Rule("x34", S.CENSUS, FOLLOWER, ("!has_outward",), ("C++", "CENSUS_END"),
         outputs=((S.CENSUS_REPLY, "taker"),),
         source="added: the end member answers the census to the new leader"),
    Rule("x35", S.CENSUS_REPLY, LEADER, (), ("TALLY",),
         source="added: the new leader learns a side's count (a balance follows if needed)"),
)
# fmt: on


def rows_for(signal: S) -> tuple[Rule, ...]:
    """The rows that react to a signal, in table order."""
    return _BY_SIGNAL.get(signal, ())


_BY_SIGNAL: dict[S, tuple[Rule, ...]] = {
    sig: tuple(rule for rule in TABLE if sig in rule.signals) for sig in S
}
