"""The canonical fingerprint of an explored state: one for all states equal up to agent names.

A state is encoded as nested tuples of ints, floats, plain strings and None, with every agent
replaced by its canonical label and every enum member by a small int, then serialised with
``marshal`` version 2 (by value: no object references, binary floats, one tag per type) and
hashed with BLAKE2b to 128 bits. Two states merge when their digests are equal; the chance
that two different states share a digest among n states is at most n(n - 1) / 2**129 (about
1.5e-27 for 10**6 states), the omission probability of hash compaction as SPIN states its own.

The encoding carries the same information as the reference encoding kept for the rare fields
(``encode``): enum members by value, agents by label, containers by their items.
"""

from __future__ import annotations

import hashlib
import marshal
from collections import Counter, defaultdict, deque
from collections.abc import Callable, Iterable
from operator import attrgetter
from typing import Any

import numpy as np

from model.protocol.agents import FormationAgent
from model.protocol.messages import Message, Payload
from model.protocol.state import (
    Alignment,
    Balance,
    Formation,
    NeighbourRole,
    Role,
    Signal,
    Status,
)

ENUM_TYPES = (Formation, Role, Status, Alignment, NeighbourRole, Balance, Signal)
ENUMS = frozenset(ENUM_TYPES)
#: Every enum value as a small int (the members are StrEnums: they hash as their value).
CODES: dict[Any, Any] = {
    v: i for i, v in enumerate(sorted({m._value_ for e in ENUM_TYPES for m in e}))
}
MARSHAL_VERSION = 2  # by value: version 3 on writes back-references that follow identity
PAYLOAD = attrgetter(*Payload.__slots__)

Encoder = Callable[[Any, dict[Any, Any], dict[int, int]], Any]


def digest(value: Any) -> bytes:
    """The 128-bit BLAKE2b digest of an encoded state."""
    return hashlib.blake2b(marshal.dumps(value, MARSHAL_VERSION), digest_size=16).digest()


def sort_key(value: Any) -> bytes:
    """A total order on encoded values of any mix of types (their serialised bytes)."""
    return marshal.dumps(value, MARSHAL_VERSION)


def substitution(agents: Iterable[FormationAgent]) -> dict[Any, Any]:
    """Enum members to their codes, and a place for each agent's label (``relabel``)."""
    subst = dict(CODES)
    subst.update((agent, -1) for agent in agents)
    return subst


def relabel(subst: dict[Any, Any], order: list[FormationAgent]) -> None:
    """Each agent of a substitution labelled by its place in ``order`` (in place)."""
    subst.update(zip(order, range(len(order)), strict=True))


def atoms(values: tuple, subst: dict[Any, Any]) -> tuple:
    """Hashable values with agents and enum members replaced (anything else as it is)."""
    return tuple(map(subst.get, values, values))


def message(msg: Message, subst: dict[Any, Any]) -> tuple:
    """A message without its accounting (cause, send time)."""
    payload = PAYLOAD(msg.payload)
    sender = msg.sender
    return (
        subst[msg.signal],
        None if sender is None else subst[sender],
        subst[msg.receiver],
        tuple(map(subst.get, payload, payload)),
    )


def _counter(value: Any, subst: dict[Any, Any], label: dict[int, int]) -> tuple:
    return tuple(sorted((str(k), encode(v, label)) for k, v in value.items())) if value else ()


def _formations(value: Any, subst: dict[Any, Any], label: dict[int, int]) -> tuple:
    return tuple(map(subst.get, value, value))


def _messages(value: Any, subst: dict[Any, Any], label: dict[int, int]) -> tuple:
    return tuple(message(m, subst) for m in value)


def _ids(value: Any, subst: dict[Any, Any], label: dict[int, int]) -> tuple:
    return tuple(sorted(map(label.__getitem__, value))) if value else ()


def _floats(value: Any, subst: dict[Any, Any], label: dict[int, int]) -> Any:
    return None if value is None else tuple(value)


def _general(value: Any, subst: dict[Any, Any], label: dict[int, int]) -> Any:
    return encode(value, label) if value else ()


#: The agent fields that hold containers, and how each is encoded (the rest are atoms).
CONTAINERS: dict[str, Encoder] = {
    "awaiting": _counter,
    "orders": _formations,
    "deferred": _messages,
    "pending_sends": _general,
    "census": _general,
    "lost_to": _ids,
    "dead": _ids,
    "offset": _floats,
}


class AgentEncoder:
    """Encodes an agent's protocol fields: the atoms in one call, then each container."""

    def __init__(self, fields: tuple[str, ...]) -> None:
        self.atoms = tuple(k for k in fields if k not in CONTAINERS)
        self.get_atoms = attrgetter(*self.atoms)
        self.containers = tuple((attrgetter(k), CONTAINERS[k]) for k in fields if k in CONTAINERS)

    def __call__(
        self, agent: FormationAgent, subst: dict[Any, Any], label: dict[int, int]
    ) -> tuple:
        """The agent's fields in labels and codes."""
        values = self.get_atoms(agent)
        rest = tuple(enc(get(agent), subst, label) for get, enc in self.containers)
        return tuple(map(subst.get, values, values)) + rest


def encode(value: Any, label: dict[int, int]) -> Any:
    """A value of any field with agents replaced by their canonical labels (the reference
    encoding, for fields rare enough not to need a fast one)."""
    kind = type(value)
    if kind in SCALARS:
        return value
    if kind in ENUMS:
        return value._value_
    if kind is FormationAgent:
        return label[value.unique_id]
    if kind is Message:
        payload = PAYLOAD(value.payload)
        return (
            str(value.signal),
            encode(value.sender, label),
            encode(value.receiver, label),
            tuple(encode(v, label) for v in payload),
        )
    if kind in SEQUENCES:
        return tuple(encode(v, label) for v in value)
    if kind in MAPPINGS:
        return tuple(sorted((str(k), encode(v, label)) for k, v in value.items()))
    if isinstance(value, np.ndarray):
        return tuple(value.tolist())
    return value


SCALARS = frozenset({int, float, bool, str, type(None)})
SEQUENCES = frozenset({list, tuple, deque})
MAPPINGS = frozenset({dict, Counter, defaultdict})
