"""Idle simulated time costs no wall time (issue 13.4): the step ticks at which nothing can
change are skipped, counted in ``model.steps`` but not run, and a run comes out bit for bit as
if every tick had run, data rows included."""

from __future__ import annotations

import json
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mesa.batchrunner import batch_run

from model import FormationModel
from model.engine.clock import CLOCK_LIMIT, add_ones, first_at_or_after, ticks_before


class EveryTick(FormationModel):
    """The same model with a step of its own: the event loop then runs every tick."""

    def step(self) -> None:
        """Mesa's step tick, unchanged."""
        super().step()


def observed(model: FormationModel) -> dict[str, Any]:
    """Everything a user can read of a run, JSON-normalised."""
    return json.loads(
        json.dumps(
            {
                "snapshot": model.snapshot(),
                "steps": model.steps,
                "time": model.time,
                "rows": model.datacollector.model_vars,
                "by_cause": sorted([*k, v] for k, v in model.network.by_cause.items()),
                "fired": dict(sorted(model.controller.fired.items())),
            }
        )
    )


@st.composite
def runs(draw: st.DrawFn) -> dict[str, Any]:
    """Scripted and spatial runs over latencies and every timing option (the reference runs
    every tick, so its cost grows with simulated time: latencies stay below 10 here)."""
    latency = draw(st.sampled_from([0.05, 0.3, 1.0, 2.5, 7.0]))
    fv = draw(st.sampled_from([0.0, 0.0, 0.1, 0.5]))
    params: dict[str, Any] = {
        "n_agents": draw(st.integers(1, 9)),
        "formation": draw(st.sampled_from(["wedge", "line", "column"])),
        "latency": latency,
        "latency_model": draw(st.sampled_from(["constant", "uniform", "exponential"])),
        "formation_velocity": fv,
        "timed_moves": fv > 0 and draw(st.booleans()),
        "rng": draw(st.integers(0, 2**16)),
    }
    if draw(st.integers(0, 3)) == 0:
        params.update(
            mode="spatial", searching_velocity=fv + 1.0, n_agents=min(params["n_agents"], 4)
        )
        return params
    params["arrival_interval"] = draw(st.sampled_from([0.0, 0.7, 3.0, 20.0])) * latency
    params["sequential"] = draw(st.booleans())
    if draw(st.booleans()):
        params["failures"] = draw(st.integers(0, 1)) if params["n_agents"] > 2 else 0
        params["leaves"] = draw(st.integers(0, 1)) if params["n_agents"] > 3 else 0
        params["loss"] = draw(st.sampled_from([0.0, 0.1]))
    if draw(st.booleans()):
        other = "line" if params["formation"] != "line" else "wedge"
        params["switches"] = [f"{other}@{draw(st.integers(0, 40)) * latency}"]
    return params


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(runs(), st.sampled_from(["run_to_rest", "in_pieces"]))
def test_skipping_idle_ticks_changes_nothing_a_user_can_read(params, how):
    models = [FormationModel(**params), EveryTick(**params)]
    for model in models:
        if how == "in_pieces":  # run_until, run_for, step at fractional times, then to rest
            model.run_until(2.5 * params["latency"])
            model.step()
            model.run_for(7.25 * params["latency"])
        model.run_to_rest()
    skipped, every = models
    assert observed(skipped) == observed(every)
    assert skipped.event_loop.ticks_run <= every.event_loop.ticks_run


def test_a_run_costs_its_events_not_its_simulated_time():
    ticks = {}
    for latency in (10.0, 1e3, 1e6, 1e9):  # the same run, slowed down
        model = FormationModel(n_agents=11, latency=latency, arrival_interval=20.0 * latency, rng=0)
        snap = model.run_to_rest()
        assert snap["at_rest"] and snap["metrics"]["messages_total"] == 116
        assert model.steps == snap["time"] > 200 * latency  # every tick due is counted
        ticks[latency] = model.event_loop.ticks_run
    # one tick after each distinct event instant (116 messages, 10 arrivals), at any latency
    assert len(set(ticks.values())) == 1 and ticks[10.0] <= 2 * 126, ticks


def test_time_spent_at_rest_adds_no_rows_and_runs_no_ticks():
    model = FormationModel(n_agents=6, rng=2)
    model.run_to_rest()
    rows, ticks, steps = len(model.datacollector.model_vars["members"]), 0, model.steps
    ticks = model.event_loop.ticks_run
    model.run_until(model.time + 1e6)
    assert len(model.datacollector.model_vars["members"]) == rows
    assert model.steps == steps + 1_000_000 and model.event_loop.ticks_run <= ticks + 1
    model.arrive_now("leader")  # and it wakes up: the horizon counts from the call
    snap = model.run_to_rest()
    assert snap["at_rest"] and snap["metrics"]["joins"] == 6


def test_a_subscription_to_the_clock_sees_every_tick():
    model = FormationModel(n_agents=3, latency=50.0, rng=0)
    seen: list[float] = []

    def record(signal) -> None:  # (held by weak reference: keep a name for it)
        seen.append(signal.additional_kwargs["new"])

    model.observe("time", "changed", record)
    model.run_until(400.0)
    assert [t for t in seen if t == int(t) and 1 <= t <= 400] == [float(t) for t in range(1, 401)]


def test_mesa_s_tick_count_is_model_steps_wherever_a_user_reads_it():
    # The loop settles Mesa's count of ticks in bulk: at an event, in a step of one's own and
    # after a run it must read as Mesa itself would have counted.
    seen: list[tuple[int, int]] = []

    class Counting(FormationModel):
        def step(self) -> None:
            seen.append((self._default_schedule.execution_count, self.steps - 1))
            super().step()

    model = Counting(n_agents=6, rng=2)

    def at_event() -> None:
        seen.append((model._default_schedule.execution_count, model.steps))

    model.schedule_event(at_event, at=7.5)
    model.run_to_rest()
    plain = FormationModel(n_agents=6, rng=2)
    plain.run_to_rest()
    assert seen and all(count == expected for count, expected in seen)
    assert plain._default_schedule.execution_count == plain.steps


def test_batch_run_still_ends_at_rest():
    rows = batch_run(
        FormationModel,
        {"n_agents": [4], "latency": [40.0]},
        number_processes=1,
        max_steps=100_000,
        display_progress=False,
        rng=[0],
    )
    assert rows[-1]["members"] == 4 and rows[-1]["time_to_rest"] is not None
    assert rows[-1]["Step"] < 100_000


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"latency": 1e16}, "latency 1e+16: expected at most 1e+12"),
        ({"arrival_interval": 1e16}, "arrival_interval 1e+16"),
        ({"beacon_period": 1e16}, "beacon_period 1e+16"),
        ({"events": [{"t": 1e16, "arrive": "leader"}]}, "the last scripted event's time 1e+16"),
    ],
)
def test_times_the_clock_cannot_count_are_one_line_errors(kwargs, named):
    with pytest.raises(ValueError) as info:
        FormationModel(**kwargs)
    assert named in str(info.value) and "\n" not in str(info.value)


def test_running_past_the_clock_limit_is_a_one_line_error():
    model = FormationModel(n_agents=2)
    with pytest.raises(ValueError, match="run_until / run_for to 1e\\+16: expected at most"):
        model.run_until(1e16)
    with pytest.raises(ValueError, match="max_time 1e\\+16"):
        model.run_to_rest(max_time=1e16)
    assert model.time == 0.0


# --- the clock's float sums --------------------------------------------------------------
@settings(max_examples=300, deadline=None)
@given(
    x=st.one_of(
        st.floats(0.0, 10.0),
        st.floats(0.0, 1e9),
        st.integers(0, 10**6).map(float),
        st.floats(2.0**50, CLOCK_LIMIT),
    ),
    k=st.integers(0, 400),
)
def test_adding_many_units_at_once_gives_the_loops_float(x, k):
    y = x
    for _ in range(k):
        y += 1.0
    assert add_ones(x, k) == y


@settings(max_examples=300, deadline=None)
@given(
    x=st.one_of(st.floats(0.0, 1e6), st.integers(0, 10**6).map(float)),
    a=st.floats(-3.0, 300.0),
    b=st.floats(-3.0, 300.0),
)
def test_counting_ticks_before_a_limit(x, a, b):
    limit, until = x + a, x + b
    k, t = ticks_before(x, limit, until)
    ticks = [add_ones(x, j) for j in range(k + 1)]
    assert all(u < limit and u <= until for u in ticks[:-1]) and t == ticks[-1]
    assert not (t < limit and t <= until)
    k2, t2 = first_at_or_after(x, limit)
    assert t2 >= limit and (k2 == 0 or add_ones(x, k2 - 1) < limit)
