"""The rule table compiled once: per signal, one generated function that finds the firing row.

Generated from ``model.rules.TABLE`` at import (the table stays the single source): each
signal's rows, in table order, become one chain of ``if`` tests that reads the ``when``
state variables and calls the ``conds`` predicates exactly as ``guard_holds`` does, first
match wins. Each row's actions, updates and outputs are resolved to callables and tuples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from model.actions import ACTIONS, KEEPS_PAYLOAD, PREDICATES, Context, act_defer
from model.rules import TABLE, Rule, rows_for
from model.state import Signal

if TYPE_CHECKING:
    from collections.abc import Callable


@dataclass(frozen=True, slots=True)
class CompiledRule:
    """One row, ready to fire: its actions as callables, its updates and outputs as tuples."""

    rule: Rule
    label: str
    actions: tuple[Callable[[Context], None], ...]
    updates: tuple[tuple[str, object], ...]
    outputs: tuple[tuple[Signal, str], ...]
    only_defers: bool  # the row does nothing but keep the message (DEFER): no copy needed
    keeps_payload: bool  # no action writes the outgoing payload: send on the one received


def compile_rule(rule: Rule) -> CompiledRule:
    """A row with its action names resolved."""
    return CompiledRule(
        rule=rule,
        label=rule.label,
        actions=tuple(ACTIONS[name] for name in rule.actions),
        updates=tuple(rule.updates.items()),
        outputs=tuple(rule.outputs),
        only_defers=rule.actions == ("DEFER",) and ACTIONS["DEFER"] is act_defer,
        keeps_payload=KEEPS_PAYLOAD.issuperset(rule.actions),
    )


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
