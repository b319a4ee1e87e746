"""The compiled engine's data layout: every state variable, payload field and code as an integer.

Agents are rows of ``G`` (int32, one column per field below) and ``X`` (float64, the frame
offset); messages are rows of ``MP`` (float64: the payload fields, then the header). Enum
values are coded by their order in the enum, sides as ``SIDE_LEFT``/``SIDE_RIGHT`` (``NOSIDE``
for none), agent addresses as row numbers (``-1`` for none). The generated kernel
(``generate.py``) reads these names as compile-time constants.
"""

from __future__ import annotations

from enum import Enum

from model.protocol.state import (
    Alignment,
    Balance,
    Formation,
    NeighbourRole,
    Role,
    Signal,
    Status,
)

ENUMS: dict[str, type[Enum]] = {
    "STATUS": Status,
    "ROLE": Role,
    "ALIGNMENT": Alignment,
    "NEIGHBOURROLE": NeighbourRole,
    "BALANCE": Balance,
    "FORMATION": Formation,
    "SIGNAL": Signal,
}


def code_of(member: Enum) -> int:
    """An enum member's code: its position in its enum."""
    return list(type(member)).index(member)


#: Agent integer fields, the columns of G (int32): the thesis's state variables and what every
#: delivery reads first (16 columns, one 64-byte cache line), then the leader's and the
#: switch's own state. A row is AGENT_ROW columns wide (128 bytes), so each row starts a line.
AGENT_FIELDS = (
    "SF", "R", "A", "RN", "B", "F",  # the thesis's state variables
    "LN", "RT",  # LeftN, RightN
    "BUSY", "HELD", "PEND",  # busy_with, held, pending_side
    "DQH", "DQT", "DQN",  # deferred mail: head, tail, count (linked through MNEXT)
    "CENSUS", "SWITCHING",  # a new leader's census under way (0: none; ``ready`` reads it)
    "LC", "RC", "LCJ",  # the leader's join counters, its last counted join
    "AWL", "AWR", "NORD", "TARGET",  # awaiting per side, orders, switch target
    "SCK",  # the switch order's cause number
    "HASOFF", "EPOCH", "LINKFROM",  # placed; the last census seen; where a Link comes from
)  # fmt: skip
AGENT_ROW = 32
#: Payload fields, the first columns of MP (model.protocol.messages.Payload), then the header.
PAYLOAD_FIELDS = (
    "PA", "PB", "PC", "PIL", "PIR", "PCOUNTED", "PSIDE", "PLN", "PRN", "PADDR",
    "PHASOFF", "POX", "POY", "PIMB", "PFORM", "PFIRST", "PEPOCH",
)  # fmt: skip
HEADER_FIELDS = ("MSIG", "MSND", "MRCV", "MCK", "MCN", "MNEXT", "MSENT")
#: Counters kept across kernel calls (C, int64).
COUNTERS = (
    "SEQ", "TOTAL", "NMEMBERS", "JL", "JR", "BAL", "REASSIGN", "SWITCHES", "LEADER",
    "NLOG", "NROWS", "HN", "NFREE", "STEPS", "TICKS_RUN", "ERR", "ERR_AGENT", "ERR_SIGNAL",
    "ERR_SENDER", "INTERNAL_SENT", "PRUNE_AT", "DELIVERED",
    "OBS_MEMBERS", "OBS_BAL", "OBS_SWITCHES", "OBS_RUNNING", "QH",
    "ORDH", "ORDT", "SWITCH_ORDERS", "NDRAWN", "PREFETCH", "PREFETCH_RECEIVER",
)  # fmt: skip
#: The counter that keeps each reported value and tally of the ledger (ledger.REPORTED, TALLIES).
COUNTER_OF = {
    "members": "NMEMBERS", "messages_total": "TOTAL", "balance_maneuvers": "BAL",
    "leader_reassignments": "REASSIGN", "switches": "SWITCHES", "joins_left": "JL",
    "joins_right": "JR", "switch_orders": "SWITCH_ORDERS",
}  # fmt: skip
#: Float values kept across calls (T, float64).
TIMES = ("NOW", "LAST_DELIVERY", "TICK", "LATENCY", "FLOOR")

SIDE_LEFT, SIDE_RIGHT, NOSIDE = 0, 1, -1
SIDES = {"left": SIDE_LEFT, "right": SIDE_RIGHT, None: NOSIDE, "": NOSIDE}
SIDE_NAMES = {SIDE_LEFT: "left", SIDE_RIGHT: "right"}
CAUSES = ("join", "balance", "switch", "internal")
LATENCY_CODES = {"constant": 0, "uniform": 1, "exponential": 2}
MET_ROLES = ("leader", "right_follower", "left_follower")
#: Event log records (LOG rows): what the ledger must learn, in order.
LOG_JOIN, LOG_BALANCE = 0, 1
LOG_WIDTH = 6  # kind, agent (join) or join index (balance), size before, role met, side; LOGT: time
#: Status codes a kernel call returns.
OK, ERR_NO_ROW, ERR_INTERNAL, ERR_UNSUPPORTED, ERR_ROOM, ERR_FULL, ERR_DRAWS, ERR_ROWS = range(8)

CONSTANTS: dict[str, int] = {}
for _prefix, _enum in ENUMS.items():
    for _member in _enum:
        CONSTANTS[f"{_prefix}_{_member.name}"] = code_of(_member)
for _group in (AGENT_FIELDS, COUNTERS, TIMES):
    CONSTANTS.update({name: k for k, name in enumerate(_group)})
CONSTANTS.update({name: k for k, name in enumerate(PAYLOAD_FIELDS + HEADER_FIELDS)})
CONSTANTS.update(
    NG=AGENT_ROW,
    NP=len(PAYLOAD_FIELDS),
    NMF=len(PAYLOAD_FIELDS) + len(HEADER_FIELDS),
    NC=len(COUNTERS),
    NT=len(TIMES),
    SIDE_LEFT=SIDE_LEFT,
    SIDE_RIGHT=SIDE_RIGHT,
    NOSIDE=NOSIDE,
    CAUSE_JOIN=0,
    CAUSE_BALANCE=1,
    CAUSE_SWITCH=2,
    CAUSE_INTERNAL=3,
    LOG_JOIN=LOG_JOIN,
    LOG_BALANCE=LOG_BALANCE,
    LOG_WIDTH=LOG_WIDTH,
    OK=OK,
    ERR_NO_ROW=ERR_NO_ROW,
    ERR_INTERNAL=ERR_INTERNAL,
    ERR_UNSUPPORTED=ERR_UNSUPPORTED,
    ERR_ROOM=ERR_ROOM,
    ERR_FULL=ERR_FULL,
    ERR_DRAWS=ERR_DRAWS,
    ERR_ROWS=ERR_ROWS,
    MET_LEADER=0,
    MET_RIGHT=1,
    MET_LEFT=2,
)
globals().update(CONSTANTS)  # (the same names, importable by the helpers module)
