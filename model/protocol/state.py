"""The thesis's state variables (section 3.3.1) and signals (Tables 3.2-3.4) as enums."""

from __future__ import annotations

from enum import StrEnum

from model.world.formation import Formation

__all__ = [
    "NOT_MESSAGES",
    "Alignment",
    "Balance",
    "Formation",
    "NeighbourRole",
    "PublicRole",
    "Role",
    "Signal",
    "Status",
]


class Role(StrEnum):
    """R: leader or follower."""

    LEADER = "leader"
    FOLLOWER = "follower"


class Status(StrEnum):
    """SF: status of formation, free or in formation."""

    FREE = "free"
    IN_FORMATION = "in_formation"


class Alignment(StrEnum):
    """A: which side of the leader a follower is on."""

    RIGHT = "right"
    LEFT = "left"


class NeighbourRole(StrEnum):
    """RN: role of the neighbour ahead (towards the leader)."""

    LEADER = "leader"
    FOLLOWER = "follower"


class Balance(StrEnum):
    """B: the leader's view of the balance between its two sides."""

    BALANCED = "balanced"
    SEMI_BALANCED = "semi_balanced"
    RIGHT_UNBALANCED = "right_unbalanced"
    LEFT_UNBALANCED = "left_unbalanced"


class PublicRole(StrEnum):
    """The role a snapshot reports: the four roles of section 3.2."""

    FREE = "free"
    LEADER = "leader"
    LEFT_FOLLOWER = "left_follower"
    RIGHT_FOLLOWER = "right_follower"


class Signal(StrEnum):
    """Every signal an agent can receive: the thesis's, then the ones this model adds."""

    # Table 3.2, joining
    DISCOVERED = "Discovered agent"
    REQUEST_INFO = "Request information"
    ANSWER_B = "Answer B-agent"
    ANSWER_C = "Answer C-agent"
    ANSWER_D = "Answer D-agent"
    L_FORWARD = "L-forward"
    R_FORWARD = "R-forward"
    R_MOVE = "R-move"
    L_MOVE = "L-move"
    # Table 3.3, balancing
    NONE = "None"
    R_BALANCE = "R-Balance"
    L_BALANCE = "L-Balance"
    LR_UPDATE = "LR-Update"
    UPDATE = "Update"
    # Table 3.4, switching
    W_SWITCH = "W-Switch"
    C_SWITCH = "C-Switch"
    L_SWITCH = "L-Switch"
    # Added by this model (docs/protocol.md, "Concurrency control")
    SWITCH_ORDER = "Switch order"
    SPLIT = "Split"
    SPLIT_ACK = "Split-ack"
    COUNT = "Count"
    HOLD = "Hold"
    HELD = "Held"
    LINK = "Link"
    # Added by this model (docs/protocol.md, "Failures, heal and resend")
    SILENCE = "Silence"
    DEPART = "Depart"
    LEAVE = "Leave"
    CLOSE = "Close"
    LOST = "Lost"
    CROWN = "Crown"
    CENSUS = "Census"
    CENSUS_REPLY = "Census-reply"
    # Added by this model (docs/protocol.md section 11, "Faults at any moment")
    DISSOLVE = "Dissolve"


#: Signals that are environment inputs rather than messages between agents (never counted).
NOT_MESSAGES = frozenset(
    {Signal.DISCOVERED, Signal.NONE, Signal.SWITCH_ORDER, Signal.SILENCE, Signal.DEPART}
)
