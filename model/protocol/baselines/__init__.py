"""The methods Table 4.1 of the thesis compares itself with, as protocols over the same engine.

``protocol="thesis"`` is the rule table (model.protocol.controller); the others are built here
(docs/baselines.md). Each is a controller the model drives exactly as it drives the thesis's:
``fire`` for a newcomer's discovery, ``deliver`` for every message, ``run_internal`` for the
leader's switch orders.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from model.protocol.baselines.assigned import Assigned
from model.protocol.baselines.common import BaselineController, BaselineSignal
from model.protocol.baselines.friends import Friends
from model.protocol.baselines.templates import Templates
from model.world import invariants

if TYPE_CHECKING:
    from model.protocol.ledger import Ledger
    from model.protocol.messages import Message

__all__ = [
    "BASELINES",
    "NOT_APPLYING",
    "PROTOCOLS",
    "BaselineController",
    "BaselineSignal",
    "check_protocol",
    "violations",
]

BASELINES: dict[str, type[BaselineController]] = {
    "assigned": Assigned,
    "friends": Friends,
    "templates": Templates,
}
PROTOCOLS = ("thesis", *BASELINES)
#: What each baseline cannot do, as (keyword, test of its value, what the method lacks).
_LACKS: dict[str, tuple[tuple[str, Callable[[Any], bool], str], ...]] = {
    name: (
        ("engine", lambda v: v != "messages", "runs on the message engine only"),
        ("departures", bool, "takes failures and leaves by the failures and leaves keywords only"),
    )
    for name in BASELINES
}
_LACKS["templates"] += (
    ("switches", bool, "cannot switch formations (Table 4.1)"),
    ("failures", bool, "has no heal: a gap in a chain of attachment points stays open"),
    ("leaves", bool, "has no heal: a gap in a chain of attachment points stays open"),
)
#: What the failures of a method need: (keyword, test of its value, why). None since assigned's
#: bully election (and its timeout) gave way to the highest id as successor (issue 31).
_FAILURES_NEED: dict[str, tuple[tuple[str, Callable[[Any], bool], str], ...]] = {}


def check_protocol(protocol: Any, **keywords: Any) -> str:
    """The protocol's name; ValueError for an unknown one or a keyword it cannot honour."""
    if not isinstance(protocol, str) or protocol not in PROTOCOLS:
        raise ValueError(f"protocol {protocol!r}: expected one of {', '.join(PROTOCOLS)}")
    for name, refused, lacks in _LACKS.get(protocol, ()):
        if name in keywords and refused(keywords[name]):
            given = name if keywords[name] is True else f"{name} {keywords[name]!r}"
            raise ValueError(f"{given} with protocol {protocol!r}: {protocol} {lacks}")
    if keywords.get("failures"):
        for name, refused, why in _FAILURES_NEED.get(protocol, ()):
            if name in keywords and refused(keywords[name]):
                raise ValueError(
                    f"failures with {name} {keywords[name]!r} and protocol {protocol!r}: {why}"
                )
    return protocol


def make_controller(protocol: str, send: Callable[[Message], None], ledger: Ledger) -> Any:
    """The baseline controller of a protocol (not for 'thesis', whose Controller is the table)."""
    return BASELINES[protocol](send, ledger)


#: At-rest invariants (PROTOCOL-NOTES numbering) a method's shape does not promise.
NOT_APPLYING: dict[str, tuple[str, ...]] = {
    "templates": ("4",),  # no balance maneuvers: the sides may differ by more than one
}


def violations(snapshot: dict[str, Any], protocol: str = "thesis") -> list[str]:
    """The at-rest invariants the snapshot breaks, of those that apply to the protocol's shape."""
    skip = NOT_APPLYING.get(protocol, ())
    return [v for v in invariants.violations(snapshot) if v.split(":", 1)[0] not in skip]


def side_difference(snapshot: dict[str, Any]) -> int:
    """|left followers - right followers| of a snapshot."""
    roles = [a["role"] for a in snapshot["agents"]]
    return abs(roles.count("left_follower") - roles.count("right_follower"))
