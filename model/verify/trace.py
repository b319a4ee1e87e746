"""Counterexample traces: saved as scenarios with a forced delivery order, and replayed."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from model.protocol.controller import ProtocolError
from model.verify.case import Case, read_verify_scenario
from model.verify.explore import terminal_problems
from model.verify.world import Transition, World


def to_json(step: Transition) -> list[Any]:
    """A transition as JSON: ["deliver", sender, receiver], ["event", group, [members]],
    ["fault", "fail" or "leave", agent] or ["timer", [members]]."""
    if step[0] in ("deliver", "fault"):
        return list(step)
    if step[0] == "timer":
        return ["timer", list(step[1])]
    return ["event", step[1], list(step[2])]


def _ids(value: Any) -> bool:
    return isinstance(value, list) and all(
        isinstance(x, int) and not isinstance(x, bool) for x in value
    )


def from_json(step: Any, where: str) -> Transition:
    """A transition from its JSON form (ValueError naming the bad step)."""
    if isinstance(step, list) and len(step) == 2 and step[0] == "timer" and _ids(step[1]):
        return ("timer", tuple(step[1]))
    fault = isinstance(step, list) and len(step) == 3 and step[0] == "fault"
    if fault and step[1] in ("fail", "leave") and _ids(step[2:]):
        return ("fault", step[1], step[2])
    ok = isinstance(step, list) and len(step) == 3 and step[0] in ("deliver", "event")
    if ok and step[0] == "deliver":
        ok = all(isinstance(x, int) and not isinstance(x, bool) for x in step[1:])
        if ok:
            return ("deliver", step[1], step[2])
    if ok and step[0] == "event":
        ok = isinstance(step[1], int) and isinstance(step[2], list)
        if ok:
            return ("event", step[1], tuple(step[2]))
    raise ValueError(
        f'{where} {step!r}: expected ["deliver", sender, receiver], ["event", group, []], '
        '["fault", "fail"|"leave", agent] or ["timer", []]'
    )


def describe(case: Case, steps: list[Transition], last: Transition | None = None) -> list[str]:
    """The steps in words, replayed on a fresh world (the failing step last, if given)."""
    world = World(case)
    lines = []
    for k, step in enumerate(steps, 1):
        lines.append(f"{k:3d}. " + "; ".join(world.apply(step)))
    if last is not None:
        head = world.network.links.get((last[1], last[2]), ())
        deliver = head and last[0] == "deliver"
        what = f"deliver {head[0].signal} {last[1]}->{last[2]}" if deliver else str(last)
        lines.append(f"{len(steps) + 1:3d}. {what}  <- fails here")
    return lines


def save(
    path: Path, case: Case, steps: list[Transition], expect: str, last: Transition | None = None
) -> None:
    """Write the counterexample as a scenario ``python -m model run --scenario`` replays."""
    order = [to_json(s) for s in steps] + ([to_json(last)] if last is not None else [])
    data = {
        "description": f"counterexample found by python -m model verify: {case.name()}",
        **case.to_json(),
        "delivery_order": order,
        "expect": expect,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")


def is_forced(path: Path | None) -> bool:
    """True for a scenario file that carries a forced delivery order."""
    if path is None:
        return False
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(data, dict) and "delivery_order" in data


def replay(path: Path) -> tuple[World, list[str], list[str]]:
    """Replay a forced order: the world at the end, the steps in words, what is wrong there.

    A gap in the rules ends the replay (it is what is wrong); a step the order names but
    the state does not allow is a ValueError.
    """
    case, data = read_verify_scenario(path)
    order = data.get("delivery_order")
    if not isinstance(order, list):
        raise ValueError(f"scenario {str(path)!r}: delivery_order must be a list of steps")
    steps = [from_json(raw, f"delivery_order[{k}]") for k, raw in enumerate(order)]
    world = World(case)
    lines: list[str] = []
    for k, step in enumerate(steps):
        if step not in world.enabled():
            raise ValueError(
                f"delivery_order[{k}] {to_json(step)!r}: not possible here; possible: "
                + ", ".join(json.dumps(to_json(t)) for t in world.enabled()[:6])
            )
        try:
            lines.append(f"{k + 1:3d}. " + "; ".join(world.apply(step)))
        except ProtocolError as exc:
            lines.append(f"{k + 1:3d}. {to_json(step)}: ProtocolError: {exc}")
            return world, lines, [f"gap in the rules: {exc}"]
    problems: list[str] = []
    if world.enabled():
        problems.append(f"not finished: {len(world.enabled())} transitions still possible")
    else:
        problems = terminal_problems(world, world.model.snapshot())
    return world, lines, problems
