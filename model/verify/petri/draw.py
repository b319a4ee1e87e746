"""Graphviz drawings of the rule table's net: one per table (join, balance, switch), one whole.

A drawing folds the unfolded net back to one box per row: the row's guard values point into
it (dashed when only read), it points to the values it sets and to the signals it sends; the
signal it reacts to points into it. ``dot`` (Debian's graphviz) renders the ``.dot`` files.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from model.protocol.rules import TABLE, Rule
from model.protocol.state import Signal
from model.verify.petri.net import row_writes

BALANCE = frozenset({"k", "n", "v", "u", "u·line", "x", "w", "w·line", "y", "z", "r"})
TABLES = ("join", "balance", "switch", "whole")


def table_of(rule: Rule) -> str:
    """Which drawing a row belongs to: join, balance, switch or failures (whole only)."""
    label = rule.label
    if label in BALANCE:
        return "balance"
    if label[0] in "ab" and label[1:].isdigit():
        return "switch"
    if label.startswith("x") and label[1:].isdigit():
        k = int(label[1:])
        return "switch" if 11 <= k <= 19 else "failures" if k >= 20 else "join"
    return "join"


def _q(text: str) -> str:
    return '"' + text.replace('"', '\\"') + '"'


def _values(wanted: object) -> list[str]:
    if isinstance(wanted, frozenset):
        return sorted(str(v) for v in wanted)
    return [str(wanted)]


def dot_source(which: str) -> str:
    """The drawing of one table (or the whole net) as Graphviz source."""
    rows = [(i, r) for i, r in enumerate(TABLE) if which == "whole" or table_of(r) == which]
    lines = [
        f"digraph {_q(which)} {{",
        "  rankdir=LR; node [fontname=Helvetica, fontsize=10]; edge [fontsize=8];",
    ]
    places: set[str] = set()
    signals: set[str] = set()
    for i, rule in rows:
        conds = f"\\n{' '.join(rule.conds)}" if rule.conds else ""
        lines.append(
            f"  r{i} [shape=box, style=filled, fillcolor=lightgrey, "
            f"label={_q(rule.label + conds)}];"
        )
        written = row_writes(rule)
        for var, wanted in rule.when.items():
            for value in _values(wanted):
                p = f"{var}={value}"
                places.add(p)
                style = "solid" if var in written else "dashed"
                lines.append(f"  {_q(p)} -> r{i} [style={style}];")
        for var, value in rule.updates.items():
            p = f"{var}={value}"
            places.add(p)
            lines.append(f"  r{i} -> {_q(p)};")
        for var in sorted(written - set(rule.updates)):
            p = f"{var}=?"
            places.add(p)
            lines.append(f"  r{i} -> {_q(p)} [style=dotted];")
        sigs = sorted(str(s) for s in rule.signals if s is not Signal.NONE)
        if len(sigs) > 3:
            sigs = [f"{len(sigs)} signals"]
        for s in sigs:
            signals.add(s)
            lines.append(f"  {_q('msg ' + s)} -> r{i};")
        for s, dest in rule.outputs:
            signals.add(str(s))
            lines.append(f"  r{i} -> {_q('msg ' + str(s))} [label={_q(dest)}];")
    for p in sorted(places):
        lines.append(f"  {_q(p)} [shape=ellipse];")
    for s in sorted(signals):
        lines.append(
            f"  {_q('msg ' + s)} [shape=ellipse, style=filled, fillcolor=lightyellow, "
            f"label={_q(s)}];"
        )
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_all(folder: Path) -> list[Path]:
    """Write every drawing's ``.dot`` and, where ``dot`` is installed, its ``.svg``."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for which in TABLES:
        dot = folder / f"net-{which}.dot"
        dot.write_text(dot_source(which), encoding="utf-8")
        written.append(dot)
        if shutil.which("dot") is not None:
            svg = folder / f"net-{which}.svg"
            subprocess.run(["dot", "-Tsvg", str(dot), "-o", str(svg)], check=True)
            written.append(svg)
    return written
