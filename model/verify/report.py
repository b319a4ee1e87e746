"""What ``python -m model verify`` prints: the summary of a search and its counterexamples."""

from __future__ import annotations

from pathlib import Path

from model.verify import trace
from model.verify.explore import Result
from model.verify.properties import Verdict, confluence, verdicts


def summary(result: Result, with_time: bool = True) -> list[str]:
    """The closing summary: sizes, then one line per property, then confluence."""
    case = result.case
    reduction = "sleep sets" if result.reduced else "none"
    took = f", {result.seconds:.2f} s" if with_time else ""
    lines = [
        f"case        {case.name()}: {case.n_agents} agents, reduction {reduction}"
        + ("" if result.complete else " (STOPPED EARLY)"),
        f"states      {result.states}, transitions {result.transitions} "
        f"({result.executed} taken), terminal states {len(result.terminals)}{took}",
        f"in flight   max {result.max_link} per link, {result.max_in_flight} in all",
    ]
    for v in verdicts(result):
        lines.append(f"{v.name:<17} {v.status:<6} {v.detail}")
    lines.append("confluence        " + confluence(result))
    return lines


def counterexamples(result: Result, save_to: Path | None) -> list[str]:
    """Each failing property's shortest trace (the first one saved as a scenario)."""
    lines: list[str] = []
    saved = False
    for v in verdicts(result):
        if v.status != "FAILS" or v.witness is None:
            continue
        steps = result.path_to(v.witness)
        lines.append(f"counterexample for {v.name!r} ({len(steps)} steps): {v.detail}")
        lines += trace.describe(result.case, steps, v.step)
        if save_to is not None and not saved:
            trace.save(save_to, result.case, steps, f"{v.name}: {v.detail}", v.step)
            lines.append(f"saved to {save_to}; replay: python -m model run --scenario {save_to}")
            saved = True
    return lines


def failed(verdict_list: list[Verdict]) -> bool:
    """True if any property fails."""
    return any(v.status == "FAILS" for v in verdict_list)
