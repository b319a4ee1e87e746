"""The rule table compiled once: per signal, one function that finds the firing row, and per
row, one function that fires it.

Generated from ``model.rules.TABLE`` at import (the table stays the single source): each
signal's rows, in table order, become one chain of ``if`` tests that reads the ``when``
state variables and calls the ``conds`` predicates exactly as ``guard_holds`` does, first
match wins. Each row becomes a straight-line function doing what ``Controller`` did by
walking the row: copy the payload (unless no action writes it), run the actions in order,
count the firing, apply the updates, send the outputs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from model.protocol.actions import ACTIONS, KEEPS_PAYLOAD, PREDICATES, Context, act_defer
from model.protocol.messages import Message
from model.protocol.rules import TABLE, Rule, rows_for
from model.protocol.state import Signal

if TYPE_CHECKING:
    from model.protocol.agents import FormationAgent
    from model.protocol.controller import Controller

#: Where a named output goes, as an expression of the generated code, for the destinations
#: that are not ``self``, ``both`` or a target an action names (``ctx.targets``).
RECEIVERS: dict[str, str] = {
    "left": "agent.left_n",
    "right": "agent.right_n",
    "sender": "msg.sender",
    "inward": "agent.neighbour(agent.inward_side)",
    "outward": "agent.neighbour(agent.outward_side)",
    "join_side": "agent.neighbour(agent.join_side)",
}

Firing = Callable[["Controller", "FormationAgent", Message], bool]


@dataclass(frozen=True, slots=True)
class CompiledRule:
    """One row, ready to fire."""

    rule: Rule
    label: str
    fire: Firing  # the row's firing; False if it only kept the message


def _firing_source(rule: Rule, env: dict[str, object]) -> str:
    """The row's firing as one function over the controller, the agent and the message."""
    env["LABEL"] = rule.label
    lines = ["def fire(controller, agent, msg):"]
    if rule.actions == ("DEFER",) and ACTIONS["DEFER"] is act_defer:
        # What act_defer does, without the payload copy it never reads.
        lines += [
            "    agent.deferred.append(msg)",
            "    controller.fired_counts[LABEL] += 1",
            "    return False",
        ]
        return "\n".join(lines)
    lines.append("    payload = msg.payload")
    if KEEPS_PAYLOAD.issuperset(rule.actions):
        lines.append("    if payload.first:  # (``first`` is never carried on)")
        lines.append("        payload = payload.copy()")
    else:
        lines.append("    payload = payload.copy()")
    lines.append("    ctx = Context(controller.ledger, agent, msg, payload, msg.cause)")
    for k, name in enumerate(rule.actions):
        env[f"a{k}"] = ACTIONS[name]
        lines.append(f"    a{k}(ctx)  # {name}")
    lines.append("    controller.fired_counts[LABEL] += 1")
    if "DEFER" in rule.actions:
        lines.append("    if ctx.deferred:")
        lines.append("        return False")
    for k, (name, value) in enumerate(rule.updates.items()):
        env[f"u{k}"] = value
        lines.append(f"    agent.{name} = u{k}")
    if any(dest not in ("self", "both") for _, dest in rule.outputs):
        lines.append("    send = controller.send")
    for k, (signal, dest) in enumerate(rule.outputs):
        env[f"s{k}"] = signal
        if dest in ("self", "both"):
            lines.append(f"    controller._emit(ctx, s{k}, {dest!r})")
            continue
        receiver = RECEIVERS.get(dest, f"ctx.targets.get({dest!r})")
        lines += [
            f"    receiver = {receiver}",
            "    if receiver is not None:",
            "        out = ctx.out",
            "        if ctx.payload_for:",
            f"            out = ctx.payload_for.get({dest!r}) or out",
            f"        send(Message(s{k}, agent, receiver, ctx.cause, out))",
        ]
    lines.append("    return True")
    return "\n".join(lines)


def firing_source(rule: Rule) -> str:
    """The Python source generated for a row's firing (what ``rules --source`` prints)."""
    return _firing_source(rule, {})


def source_of_label(label: str) -> str:
    """The generated firing code of every row with this label, each headed by its guard."""
    rows = [rule for rule in TABLE if rule.label == label]
    if not rows:
        known = ", ".join(dict.fromkeys(rule.label for rule in TABLE))
        raise ValueError(f"rule label {label!r}: expected one of {known}")
    blocks = []
    for rule in rows:
        signals = ", ".join(sorted(str(s) for s in rule.signals))
        guard = [f"{k}={v}" for k, v in rule.when.items()] + list(rule.conds)
        blocks.append(
            f"# row {rule.label} ({rule.source}): on {signals}"
            + (f" when {' '.join(guard)}" if guard else "")
            + "\n"
            + firing_source(rule)
        )
    return "\n\n".join(blocks)


def compile_firing(rule: Rule) -> Firing:
    """The row's firing function, generated from the row's data."""
    env: dict[str, object] = {"Context": Context, "Message": Message}
    exec(_firing_source(rule, env), env)  # the source is built from the table's data only
    return env["fire"]


def compile_rule(rule: Rule) -> CompiledRule:
    """A row with its firing generated."""
    return CompiledRule(rule=rule, label=rule.label, fire=compile_firing(rule))


COMPILED: dict[int, CompiledRule] = {id(rule): compile_rule(rule) for rule in TABLE}

Selector = "Callable[[FormationAgent, Message], CompiledRule | None]"


def _guard_source(rule: Rule, index: int, env: dict[str, object]) -> str:
    """The row's guard as one Python expression over ``agent`` and ``msg``."""
    terms = []
    for k, (name, wanted) in enumerate(rule.when.items()):
        ref = f"w{index}_{k}"
        env[ref] = wanted
        value = f"agent.{name}" if name.isidentifier() else f"getattr(agent, {name!r})"
        terms.append(f"{value} in {ref}" if isinstance(wanted, frozenset) else f"{value} is {ref}")
    for k, cond in enumerate(rule.conds):
        ref = f"p{index}_{k}"
        env[ref] = PREDICATES[cond.lstrip("!")]
        # Same test as guard_holds: predicate(agent, msg) != negate.
        terms.append(f"{ref}(agent, msg) != {cond.startswith('!')}")
    return " and ".join(terms) or "True"


def compile_selector(rules: tuple[Rule, ...]) -> Selector:
    """One function returning the first of these rows whose guard holds (or None)."""
    env: dict[str, object] = {}
    lines = ["def select(agent, msg):"]
    for i, rule in enumerate(rules):
        env[f"r{i}"] = COMPILED[id(rule)]
        lines.append(f"    if {_guard_source(rule, i, env)}:")
        lines.append(f"        return r{i}")
    lines.append("    return None")
    exec("\n".join(lines), env)  # the source is built above from the table's data only
    return env["select"]


#: Per signal, the selector over all its rows, and over its rows less the deferral rows (an
#: agent in formation that is not busy, waiting for an address or holding matches none of them).
SELECT_ALL: dict[Signal, Selector] = {sig: compile_selector(rows_for(sig)) for sig in Signal}
SELECT_UNBLOCKED: dict[Signal, Selector] = {
    sig: compile_selector(tuple(r for r in rows_for(sig) if "DEFER" not in r.actions))
    for sig in Signal
}
