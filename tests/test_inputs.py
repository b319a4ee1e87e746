"""Bad input through the Python API: a ValueError whose one-line message names the bad value
and what is allowed; and the good input of the issue (scenarios, batch runs, moving and timed
formations) that must come to rest valid."""

from __future__ import annotations

import collections.abc
import json
import math
import re
import types
import typing
from typing import Any

import mesa
import pytest
from helpers import EXAMPLE_SCENARIO, run_valid

from model import FormationModel


def fragments(*parts: str) -> str:
    """A pattern matching the parts, in this order, anywhere in the message."""
    return ".*".join(re.escape(p) for p in parts)


def assert_one_line(excinfo: pytest.ExceptionInfo) -> None:
    """The error's message is a single non-empty line."""
    message = str(excinfo.value)
    assert message.strip(), "empty error message"
    assert "\n" not in message, f"message is not one line: {message!r}"


def scenario_with(**changes: Any) -> dict[str, Any]:
    """The example scenario with top-level keys changed (a value None removes the key)."""
    scenario = {**EXAMPLE_SCENARIO, **changes}
    return {k: v for k, v in scenario.items() if v is not None}


def with_event(event: dict[str, Any]) -> dict[str, Any]:
    """The example scenario with one more event appended."""
    return scenario_with(events=[*EXAMPLE_SCENARIO["events"], event])


# --- FormationModel keywords -------------------------------------------------------------

BAD_KEYWORDS = [
    pytest.param(
        {"formation": "blob"},
        fragments("formation 'blob'", "line, wedge, column"),
        id="unknown-formation",
    ),
    pytest.param(
        {"arrival": "nowhere"},
        fragments("arrival 'nowhere'", "random, leader, left_end, right_end, alternate_ends"),
        id="unknown-arrival-policy",
    ),
    pytest.param({"n_agents": 0}, fragments("n_agents 0", "integer >= 1"), id="n-agents-zero"),
    pytest.param(
        {"n_agents": 10**9},
        fragments("n_agents 1000000000", "at most 1,000,000", "built up front"),
        id="n-agents-beyond-the-bound",
    ),
    pytest.param(
        {"events": [[[[[[[[[[[[[[[[[[[[{"t": 0, "arrive": "leader"}]]]]]]]]]]]]]]]]]]]]},
        fragments("events", "nested more than 16 deep"),
        id="events-nested-20-deep",
    ),
    pytest.param(
        {"n_agents": -3}, fragments("n_agents -3", "integer >= 1"), id="n-agents-negative"
    ),
    pytest.param(
        {"n_agents": 2.5}, fragments("n_agents 2.5", "integer >= 1"), id="n-agents-fraction"
    ),
    pytest.param(
        {"n_agents": True}, fragments("n_agents True", "integer >= 1"), id="n-agents-bool"
    ),
    pytest.param(
        {"arrival_interval": -1.0},
        fragments("arrival_interval -1", ">= 0"),
        id="arrival-interval-negative",
    ),
    pytest.param({"latency": 0}, fragments("latency 0", "> 0"), id="latency-zero"),
    pytest.param({"latency": -2.0}, fragments("latency -2", "> 0"), id="latency-negative"),
    pytest.param({"latency": math.nan}, fragments("latency nan", "> 0"), id="latency-nan"),
    pytest.param(
        {"latency_model": "gauss"},
        fragments("latency_model 'gauss'", "constant, uniform, exponential"),
        id="unknown-latency-model",
    ),
    pytest.param({"spacing": 0}, fragments("spacing 0", "> 0"), id="spacing-zero"),
    pytest.param({"heading": [0, 0]}, fragments("heading [0, 0]", "non-zero"), id="heading-zero"),
    pytest.param({"heading": [1]}, fragments("heading [1]", "two numbers"), id="heading-short"),
    pytest.param(
        {"heading": ["north", "east"]},
        fragments("heading", "north", "number"),
        id="heading-not-numbers",
    ),
    pytest.param(
        {"timed_moves": True, "formation_velocity": 0},
        fragments("timed_moves=True with formation_velocity 0", "formation_velocity > 0"),
        id="timed-moves-without-velocity",
    ),
    pytest.param(
        {"events": EXAMPLE_SCENARIO["events"], "n_agents": 5},
        fragments("events given together with n_agents or arrival"),
        id="events-with-n-agents",
    ),
    pytest.param(
        {"events": EXAMPLE_SCENARIO["events"], "arrival": "leader"},
        fragments("events given together with n_agents or arrival"),
        id="events-with-arrival",
    ),
    pytest.param(
        {"switches": ["line"]},
        fragments("switches[0] 'line'", "FORMATION@TIME"),
        id="switch-without-time",
    ),
    pytest.param(
        {"switches": ["line@x"]},
        fragments("switches[0] 'line@x'", "'x' is not a number"),
        id="switch-time-not-a-number",
    ),
    pytest.param(
        {"switches": ["blob@3"]},
        fragments("switches[0] formation 'blob'", "line, wedge, column"),
        id="switch-to-unknown-formation",
    ),
    pytest.param(
        {"formation": "wedge", "switches": ["wedge@10"]},
        fragments("switch at t=10 to 'wedge'", "already 'wedge'", "allowed: line, column"),
        id="switch-to-initial-shape",
    ),
    pytest.param(
        {"formation": "wedge", "switches": ["line@5", "line@9"]},
        fragments("switch at t=9 to 'line'", "already 'line'", "allowed: wedge, column"),
        id="switch-twice-to-same-shape",
    ),
]


@pytest.mark.parametrize(("kwargs", "pattern"), BAD_KEYWORDS)
def test_bad_keyword_raises_one_line_value_error(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern) as excinfo:
        FormationModel(**kwargs)
    assert_one_line(excinfo)


# --- every keyword, every wrong type --------------------------------------------------------
WRONG_TYPES = [5, 2.5, "x", True, None, [], [5], ["x"], {}, {"a": 1}, object(), b"x", (1.0, 2.0)]


def fits(value: Any, hint: Any) -> bool:
    """True if a value has the type a keyword's annotation allows (numbers: no bools)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(fits(value, a) for a in args)
    if hint is type(None):
        return value is None
    if hint is bool:
        return isinstance(value, bool)
    if hint in (int, float):
        ok = isinstance(value, int) if hint is int else isinstance(value, int | float)
        return ok and not isinstance(value, bool)
    if hint is str:
        return isinstance(value, str)
    if origin is tuple:
        return (
            isinstance(value, tuple)
            and len(value) == len(args)
            and all(fits(v, a) for v, a in zip(value, args, strict=True))
        )
    if origin is collections.abc.Sequence:
        return (
            isinstance(value, collections.abc.Sequence)
            and not isinstance(value, str | bytes)
            and all(fits(v, args[0]) for v in value)
        )
    if origin is collections.abc.Mapping:
        return isinstance(value, collections.abc.Mapping) and all(
            fits(k, args[0]) and fits(v, args[1]) for k, v in value.items()
        )
    return isinstance(hint, type) and isinstance(value, hint)


HINTS = typing.get_type_hints(FormationModel.__init__)
WRONG = [
    pytest.param(name, value, id=f"{name}={value!r}")
    for name, hint in HINTS.items()
    if name != "return"
    for value in WRONG_TYPES
    if not fits(value, hint) and not (name == "switches" and isinstance(value, str))
]


def test_every_keyword_gets_wrong_types_tried():
    assert {p.values[0] for p in WRONG} == set(HINTS) - {"return"}


@pytest.mark.parametrize(("name", "value"), WRONG)
def test_a_keyword_of_the_wrong_type_is_a_one_line_value_error_naming_it(name, value):
    with pytest.raises(ValueError) as excinfo:
        FormationModel(**{name: value})
    assert_one_line(excinfo)
    assert name in str(excinfo.value)


def test_switches_given_as_a_number_is_a_one_line_error():
    with pytest.raises(ValueError, match=fragments("switches 5", "a list of switch orders")):
        FormationModel(n_agents=3, switches=5)


# --- order_switch ------------------------------------------------------------------------


def test_order_switch_to_current_shape_is_refused_and_changes_nothing():
    model = FormationModel(n_agents=4, formation="wedge", rng=0)
    before = run_valid(model)
    with pytest.raises(ValueError, match=fragments("to 'wedge'", "allowed: line, column")) as e:
        model.order_switch("wedge")
    assert_one_line(e)
    after = run_valid(model)
    assert after["formation"] == "wedge"
    assert after["metrics"]["switches"] == 0
    assert after["metrics"]["messages_total"] == before["metrics"]["messages_total"]


def test_order_switch_to_already_ordered_shape_is_refused():
    model = FormationModel(n_agents=4, formation="wedge", rng=0)
    run_valid(model)
    model.order_switch("line")
    with pytest.raises(ValueError, match=fragments("to 'line'", "allowed: wedge, column")) as e:
        model.order_switch("line")
    assert_one_line(e)
    after = run_valid(model)
    assert after["formation"] == "line"
    assert after["metrics"]["switches"] == 1


def test_order_switch_to_unknown_shape_names_the_allowed_ones():
    model = FormationModel(n_agents=3, rng=0)
    with pytest.raises(ValueError, match=fragments("'blob'", "line, wedge, column")) as e:
        model.order_switch("blob")
    assert_one_line(e)


# --- scenario dicts ----------------------------------------------------------------------

BAD_SCENARIOS = [
    pytest.param(
        scenario_with(colour="red"),
        fragments(
            "unknown key 'colour'",
            "allowed: balance_first, beacon_period",
            "description, drift, events",
        ),
        id="unknown-top-level-key",
    ),
    pytest.param(
        scenario_with(events=None),
        fragments("missing key 'events'"),
        id="missing-events",
    ),
    pytest.param(
        with_event({"t": 5, "arrive": "leader", "when": 3}),
        fragments("events[5]: unknown key 'when'", "allowed: t, arrive, switch, fail, leave"),
        id="event-with-unknown-key",
    ),
    pytest.param(
        with_event({"t": 5, "arrive": "leader", "switch": "column"}),
        fragments("events[5]", "exactly one of arrive, switch, fail, leave"),
        id="event-with-arrive-and-switch",
    ),
    pytest.param(
        with_event({"t": 5}),
        fragments("events[5]", "exactly one of arrive, switch, fail, leave"),
        id="event-with-neither-arrive-nor-switch",
    ),
    pytest.param(
        with_event({"t": -1, "arrive": "leader"}),
        fragments("events[5].t -1", ">= 0"),
        id="event-negative-time",
    ),
    pytest.param(
        with_event({"t": 5, "arrive": "middle"}),
        fragments("events[5] 'middle'", "leader, left_end, right_end, random", '"side"'),
        id="bad-selector-string",
    ),
    pytest.param(
        with_event({"t": 5, "arrive": {"side": "up", "index": 1}}),
        fragments("events[5].side 'up'", "left, right"),
        id="bad-side",
    ),
    pytest.param(
        with_event({"t": 5, "arrive": {"side": "left", "index": -1}}),
        fragments("events[5].index -1", "integer >= 0"),
        id="negative-index",
    ),
]


@pytest.mark.parametrize(("scenario", "pattern"), BAD_SCENARIOS)
def test_bad_scenario_dict_raises_one_line_value_error(scenario, pattern):
    with pytest.raises(ValueError, match=pattern) as excinfo:
        FormationModel.from_scenario(scenario)
    assert_one_line(excinfo)


# --- scenario files ----------------------------------------------------------------------


def test_malformed_json_file_names_the_file_and_the_line(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"events": [\n  {"t": 0,, }\n]}', encoding="utf-8")
    with pytest.raises(ValueError, match=fragments("broken.json", "line 2")) as excinfo:
        FormationModel.from_scenario(path)
    assert_one_line(excinfo)


def test_missing_scenario_file_names_the_file(tmp_path):
    path = tmp_path / "absent.json"
    with pytest.raises(ValueError, match=fragments("absent.json", "cannot read")) as excinfo:
        FormationModel.from_scenario(str(path))
    assert_one_line(excinfo)


def test_json_array_scenario_file_asks_for_an_object(tmp_path):
    path = tmp_path / "array.json"
    path.write_text(json.dumps([EXAMPLE_SCENARIO]), encoding="utf-8")
    with pytest.raises(ValueError, match=fragments("array.json", "expected a JSON object")) as e:
        FormationModel.from_scenario(path)
    assert_one_line(e)


def test_scenario_file_that_is_not_utf8_names_the_file(tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"description": "caf\xe9", "events": []}')
    with pytest.raises(ValueError, match=fragments("latin1.json")) as excinfo:
        FormationModel.from_scenario(path)
    assert_one_line(excinfo)


# --- good input --------------------------------------------------------------------------


@pytest.mark.parametrize("as_file", [False, True], ids=["dict", "json-file"])
def test_example_scenario_comes_to_rest_as_a_valid_line(tmp_path, as_file):
    source: Any = EXAMPLE_SCENARIO
    if as_file:
        source = tmp_path / "example.json"
        source.write_text(json.dumps(EXAMPLE_SCENARIO), encoding="utf-8")
    snapshot = run_valid(FormationModel.from_scenario(source, rng=0))
    assert snapshot["formation"] == "line"
    assert len(snapshot["agents"]) == 5
    assert snapshot["metrics"]["switches"] == 1


def test_batch_run_gives_one_complete_row_per_run():
    rows = mesa.batch_run(
        FormationModel,
        parameters={"n_agents": [3, 6], "formation": ["wedge", "line"]},
        rng=[0, 1],
        max_steps=2000,
        number_processes=1,
        display_progress=False,
    )
    assert len(rows) == 8
    runs = {(r["n_agents"], r["formation"], r["rng"]) for r in rows}
    assert len(runs) == 8, "every parameter combination and seed has its own row"
    for row in rows:
        assert row["members"] == row["n_agents"], row
        assert row["messages_total"] > 0, row
        assert row["time_to_rest"] is not None, row


def test_timed_moves_come_to_rest_valid_and_take_longer():
    timed = run_valid(FormationModel(n_agents=9, formation_velocity=0.5, timed_moves=True, rng=1))
    instant = run_valid(FormationModel(n_agents=9, formation_velocity=0.5, rng=1))
    assert timed["metrics"]["time_to_rest"] > instant["metrics"]["time_to_rest"]


def test_moving_formation_travels_along_its_heading():
    velocity = 0.2
    moving = run_valid(FormationModel(n_agents=6, formation_velocity=velocity, rng=0))
    still = run_valid(FormationModel(n_agents=6, rng=0))
    assert moving["time"] == still["time"], "moving does not change the protocol's timing"
    travelled = velocity * moving["time"]
    assert travelled > 0
    leader = next(a for a in moving["agents"] if a["role"] == "leader")
    still_leader = next(a for a in still["agents"] if a["role"] == "leader")
    assert leader["id"] == still_leader["id"]
    assert leader["pos"][1] > 0
    dx = leader["pos"][0] - still_leader["pos"][0]
    dy = leader["pos"][1] - still_leader["pos"][1]
    assert dx == pytest.approx(0.0, abs=1e-9)
    assert dy == pytest.approx(travelled)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -1, "3", None, True])
@pytest.mark.parametrize("method", ["run_for", "run_until"])
def test_run_for_and_run_until_refuse_what_is_no_time(method, value):
    model = FormationModel(n_agents=3, rng=0)
    with pytest.raises(ValueError, match=f"{method} .* expected a number >= 0") as excinfo:
        getattr(model, method)(value)
    assert_one_line(excinfo)
    assert model.time == 0.0


def test_a_scenario_nested_beyond_what_json_reads_is_one_line(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text('{"formation": "wedge", "events": ' + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(ValueError, match="nested deeper than JSON reading allows") as excinfo:
        FormationModel.from_scenario(path)
    assert_one_line(excinfo)
