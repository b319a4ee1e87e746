"""The compiled engine gives exactly the per-message engine's results (docs/engines.md).

Every message is delivered one by one by the numba kernel generated from the rule table; the
golden record and random scenarios compare it with ``engine="messages"`` bit for bit, which is
also the check that each action's kernel form agrees with its Python form.
"""

from __future__ import annotations

import json
from typing import Any

import pytest
from helpers import assert_same, both, random_events
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import engine_runs

from model import ARRIVAL_POLICIES, FormationModel
from model.engine.compiled.generate import kernel_module_source, missing_forms, row_kernel_source
from model.protocol.rules import TABLE
from tests.golden_cases import GOLDEN, cases, record

#: The golden cases the compiled engine covers (the others use traces, timed moves, spatial
#: mode, failures or loss, which it refuses).
COVERED = sorted(
    [f"seq-{f}-{p}" for f in ("wedge", "line", "column") for p in ARRIVAL_POLICIES]
    + [f"concurrent-{f}" for f in ("wedge-0.0", "line-0.0", "column-0.0", "wedge-0.5", "line-3.0")]
    + ["velocity-untimed", "by-steps", "big-concurrent", "big-sequential", "fractional-advances"]
    + [f"events-{k}" for k in range(8)]
    + [f"switches-{k}" for k in range(4)]
    + ["then-switch-arrive", "then-arrive-switch"]
)


def covered(params: dict[str, Any]) -> bool:
    """True when the compiled engine takes the case (it refuses the others in one line)."""
    kwargs = {k: v for k, v in params.items() if k not in ("then", "by_steps", "fractional")}
    try:
        FormationModel(engine="compiled", **kwargs)
    except ValueError as exc:
        assert "engine 'compiled'" in str(exc) and "\n" not in str(exc)
        return False
    return True


def test_the_covered_golden_cases_are_the_ones_listed():
    assert sorted(name for name, params in cases().items() if covered(params)) == COVERED


@pytest.mark.parametrize("name", COVERED)
def test_compiled_matches_the_golden_record(name):
    want = json.loads(GOLDEN.read_text())[name]
    got = record({**cases()[name], "engine": "compiled"})
    for key in want:
        assert got[key] == want[key], f"{name}: {key} differs from the golden record"


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(engine_runs())
def test_compiled_matches_messages_on_random_scenarios(params):
    assert_same(*both("compiled", **params))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10**6), st.sampled_from([1.0, 0.3, 4.0]))
def test_compiled_matches_messages_on_scripted_bursts(seed, latency):
    formation, events, latency_model = random_events(seed)
    messages, compiled = both(
        "compiled",
        formation=formation,
        events=events,
        latency=latency,
        latency_model=latency_model,
        rng=seed,
    )
    assert_same(messages, compiled)


def test_arrivals_after_rest_and_a_larger_burst_match():
    runs = []
    for engine in ("messages", "compiled"):
        model = FormationModel(n_agents=60, arrival_interval=0.0, rng=5, engine=engine)
        model.run_to_rest()
        for selector in ("left_end", "random", {"side": "right", "index": 3}):
            model.arrive_now(selector)
        model.run_to_rest()
        runs.append(model)
    assert_same(*runs)


@pytest.mark.parametrize(
    ("keywords", "named"),
    [
        ({"loss": 0.05}, "loss 0.05"),
        ({"failures": 1}, "failures 1"),
        ({"leaves": 1}, "leaves 1"),
        ({"events": [{"t": 0, "arrive": "leader"}, {"t": 50, "fail": "leader"}]}, "fail or leave"),
        ({"timed_moves": True, "formation_velocity": 1.0}, "timed_moves=True"),
        ({"trace": True}, "trace=True"),
        ({"mode": "spatial", "formation_velocity": 0.1}, "mode 'spatial'"),
        ({"protocol": "assigned"}, "protocol 'assigned'"),
    ],
)
def test_what_the_kernel_lacks_is_refused_in_one_line(keywords, named):
    params = {"n_agents": 5, **keywords}
    if "events" in keywords:
        params.pop("n_agents")
    with pytest.raises(ValueError, match="engine 'compiled'") as caught:
        FormationModel(engine="compiled", **params)
    message = str(caught.value)
    assert named in message and "\n" not in message


def test_outside_calls_the_kernel_lacks_are_refused():
    model = FormationModel(n_agents=5, engine="compiled", rng=1)
    model.run_to_rest()
    with pytest.raises(ValueError, match="engine 'compiled' with member_departs"):
        model.member_departs(model.members[1])


def test_the_kernel_is_generated_from_every_row_of_the_table():
    source = kernel_module_source()
    for index, rule in enumerate(TABLE):
        assert f"r = {index}  # {rule.label}" in source  # its guard picks it
        assert f"# row {rule.label}: {rule.source}" in source  # its body is there
    lacking = {rule.label for rule in TABLE if missing_forms(rule)}
    heal_rows = {r.label for r in TABLE if r.label[1:].isdigit() and 20 <= int(r.label[1:]) <= 42}
    # only rows of failures and leaves lack a kernel form (the engine refuses those keywords)
    assert {"x20", "x22", "x25", "x29", "x35", "x37"} <= lacking <= heal_rows


def test_a_row_prints_what_it_became():
    text = row_kernel_source("j")
    assert "# row j (table row" in text and "G[a, R] == ROLE_LEADER" in text
    assert "# COUNT" in text and "# CROSS" in text
    with pytest.raises(ValueError, match="rule label 'nope'"):
        row_kernel_source("nope")


def test_the_command_line_prints_what_a_row_became(capsys):
    from model.io.cli import main

    assert main(["rules", "--source", "m", "--engine", "compiled"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# row m (table row") and "# COUNT" in out and "SIGNAL_R_FORWARD" in out
    assert main(["rules", "--source", "zz", "--engine", "compiled"]) == 2


def test_a_compiled_run_is_keyed_as_the_same_run_of_the_per_message_engine():
    from batch.sweep import load_sweep

    runs = list(load_sweep("batch/sweeps/default.toml").runs())
    assert dict(runs[0].params)["engine"] == "compiled"
    messages = [type(run)(tuple((k, "messages" if k == "engine" else v) for k, v in run.params),
                          run.seed, run.max_time, run.time_limit) for run in runs[:5]]  # fmt: skip
    assert [run.key for run in runs[:5]] == [run.key for run in messages]


def test_messages_in_flight_mid_run_are_the_same():
    runs = []
    for engine in ("messages", "compiled"):
        model = FormationModel(n_agents=30, arrival_interval=0.0, rng=1, engine=engine)
        model.run_until(6.0)
        runs.append(
            sorted(
                (str(m.signal), due, m.receiver.unique_id, m.sender.unique_id, m.cause)
                for m, due in model.network.in_flight()
            )
        )
    assert runs[0] == runs[1] and runs[0]


def test_a_call_that_collects_more_data_rows_than_it_has_room_for_grows_them():
    # Regression (found by an outside review): one run-ahead call past many switch orders
    # wrote more data-collection rows than ROWS held (24 here, 32 written), past its end
    # (no bounds checks in the kernel: a corrupted heap, or an IndexError after the call).
    orders = [
        "column@5",
        "wedge@5",
        "column@5",
        "line@7",
        "wedge@7",
        "column@10",
        "line@13",
        "column@13",
        "wedge@13",
        "column@16",
        "wedge@18",
        "line@18",
        "column@18",
        "line@18",
        "wedge@18",
        "line@18",
        "column@18",
        "wedge@18",
        "line@18",
        "wedge@18",
        "line@18",
        "column@18",
        "wedge@20",
        "column@20",
        "line@20",
        "column@20",
        "line@22",
        "wedge@22",
    ]
    messages, compiled = both(
        "compiled", n_agents=3, formation="wedge", switches=orders, arrival_interval=1.0, rng=4
    )
    assert len(compiled.datacollector.model_vars["members"]) > 24
    assert_same(messages, compiled)


def test_an_integer_arrival_interval_runs_on_the_one_compiled_kernel():
    # (issue 24, defect 5: an int ``arrival_interval`` made ``head_time`` int64, and numba
    # compiled a second kernel for it)
    FormationModel(n_agents=4, arrival_interval=1.0, engine="compiled", rng=0).run_to_rest()
    model = FormationModel(n_agents=6, arrival_interval=3, engine="compiled", rng=0)
    model.run_to_rest()
    assert len(model.engine.kernel.signatures) == 1
