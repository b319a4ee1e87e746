"""The rule table written out as Markdown, for docs/protocol.md."""

from __future__ import annotations

from model.protocol.rules import TABLE, Rule
from model.verify.docs import fill_region


def _value(v: object) -> str:
    if isinstance(v, frozenset):
        return "|".join(sorted(str(x) for x in v))
    return str(v)


def _signal(rule: Rule) -> str:
    sigs = rule.signals
    if len(sigs) > 3:
        return "any"
    return ", ".join(sorted(str(s) for s in sigs))


def rule_row(rule: Rule) -> str:
    """One Markdown table row for a rule."""
    guard = [f"{k}={_value(v)}" for k, v in rule.when.items()] + list(rule.conds)
    updates = [f"{k}:={_value(v)}" for k, v in rule.updates.items()]
    outputs = [f"{s} → {d}" for s, d in rule.outputs]
    cells = [
        f"`{rule.label}`",
        _signal(rule),
        " ".join(guard) or "—",
        ", ".join(rule.actions) or "—",
        ", ".join(updates) or "—",
        ", ".join(outputs) or "—",
        rule.source,
    ]
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def markdown_table() -> str:
    """The whole table, in the order the dispatcher tries the rows."""
    head = "| label | input signal | guard | actions | updates | outputs | source |"
    rule = "|---|---|---|---|---|---|---|"
    return "\n".join([head, rule, *(rule_row(r) for r in TABLE)])


BEGIN, END = "<!-- rules:begin -->", "<!-- rules:end -->"


def with_table(document: str) -> str:
    """The document with the generated table between its markers."""
    return fill_region(document, BEGIN, END, markdown_table())
