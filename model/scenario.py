"""Scenario files: a JSON object of FormationModel keywords and events, read and checked."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from model.modes.script import MAX_NESTING, check_nesting, parse_events
from model.params import SCENARIO_KEYS


def read_scenario(source: Mapping[str, Any] | str | Path) -> dict[str, Any]:
    """A scenario as FormationModel keywords, from a dict or a JSON file."""
    where = "scenario"
    if isinstance(source, str | Path):
        path = Path(source)
        where = f"scenario {str(path)!r}"
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ValueError(f"{where}: cannot read ({exc.strerror})") from None
        except UnicodeDecodeError as exc:
            raise ValueError(f"{where}: not UTF-8 text (byte {exc.start})") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(
                f"{where}: not valid JSON (line {exc.lineno} column {exc.colno}: {exc.msg})"
            ) from None
        except RecursionError:
            raise ValueError(
                f"{where}: lists and objects nested deeper than JSON reading allows; expected "
                "flat keyword values and a list of events"
            ) from None
    else:
        data = source
    check_nesting(data, where, MAX_NESTING + 1)
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a JSON object with formation and events")
    unknown = sorted(set(data) - set(SCENARIO_KEYS))
    if unknown:
        raise ValueError(
            f"{where}: unknown key {unknown[0]!r}; allowed: {', '.join(SCENARIO_KEYS)}"
        )
    spatial = data.get("mode") == "spatial"
    if "events" not in data and not spatial:
        raise ValueError(f"{where}: missing key 'events' (a list of arrive, switch, fail, leave)")
    if spatial and "events" in data:
        raise ValueError(f"{where}: 'events' with mode 'spatial': free agents find the formation")
    if "n_agents" in data and not spatial:
        raise ValueError(f"{where}: 'n_agents' needs mode 'spatial' (else the events say who)")
    kwargs = {k: v for k, v in data.items() if k != "description"}
    if not spatial:
        kwargs["events"] = parse_events(data["events"], f"{where} events")
    if "heading" in kwargs and isinstance(kwargs["heading"], list):
        kwargs["heading"] = tuple(kwargs["heading"])
    return kwargs
