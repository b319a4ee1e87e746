"""The wave engine gives exactly the per-message engine's results (docs/protocol.md section 12)."""

from __future__ import annotations

import pytest
from helpers import assert_same, both, random_events
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import engine_runs

from model import ARRIVAL_POLICIES, FORMATIONS, FormationModel
from model.world.shape import chain_positions

# (every comparison here passes ``every_row=False``: the wave engine's bulk joins collect other
# data rows between events than the per-message engine, the last row the same; see
# helpers.assert_same)


@settings(max_examples=35, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# (the wave engine refuses the random latency models; mostly sequential runs, where it
# applies joins in bulk)
@given(
    engine_runs(
        large_one_in=20, sequential_share=(4, 5), switches_one_in=4, latency_models=("constant",)
    )
)
def test_waves_match_messages_on_random_scenarios(params):
    messages, waves = both("waves", **params)
    assert_same(messages, waves, every_row=False)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.sampled_from([1.0, 0.3, 4.0]))
def test_waves_match_messages_on_scripted_scenarios_with_switches(seed, latency):
    formation, events, _ = random_events(seed)
    messages, waves = both("waves", formation=formation, events=events, latency=latency, rng=seed)
    assert_same(messages, waves, every_row=False)


@pytest.mark.parametrize("formation", FORMATIONS)
@pytest.mark.parametrize("policy", ARRIVAL_POLICIES)
def test_sequential_joins_are_all_applied_in_bulk(formation, policy):
    messages, waves = both(
        "waves", n_agents=30, formation=formation, arrival=policy, sequential=True, rng=3
    )
    assert waves.engine.episodes == 29 and waves.engine.fallbacks == 0
    assert_same(messages, waves, every_row=False)


def test_overlapping_joins_fall_back_to_messages():
    messages, waves = both("waves", n_agents=25, arrival="random", arrival_interval=0.0, rng=1)
    assert waves.engine.fallbacks > 0
    assert_same(messages, waves, every_row=False)


def test_a_fallback_does_the_work_of_the_engine_it_falls_back_to_and_no_more():
    # issue 13.5: overlapping joins at a long latency ran tick by tick through Mesa's step(),
    # entering the event loop once per time unit (about 9x the per-message engine's cost)
    messages, waves = both("waves", n_agents=11, latency=2e4, rng=0)
    assert waves.engine.fallbacks == 10 and waves.engine.episodes == 0
    assert_same(messages, waves, every_row=False)
    assert waves.steps == messages.steps
    assert waves.event_loop.ticks_run == messages.event_loop.ticks_run
    assert waves.event_loop.entries == messages.event_loop.entries == 1


def test_the_message_engine_continues_from_wave_built_joins_through_switches():
    messages, waves = both(
        "waves",
        n_agents=40,
        formation="wedge",
        arrival="random",
        sequential=True,
        arrival_interval=2.0,
        switches=["column@300", "line@700", "wedge@1100"],
        rng=7,
    )
    assert waves.engine.episodes > 0 and waves.engine.fallbacks > 0
    assert waves.switches == 3
    assert_same(messages, waves, every_row=False)


def test_order_switch_after_a_wave_built_formation_matches():
    runs = []
    for engine in ("messages", "waves"):
        model = FormationModel(
            n_agents=20, arrival="right_end", sequential=True, rng=2, engine=engine
        )
        model.run_to_rest()
        model.order_switch("column")
        model.run_to_rest()
        model.arrive_now("left_end")
        model.run_to_rest()
        runs.append(model)
    assert_same(*runs, every_row=False)


def test_idle_time_between_sequential_arrivals_costs_no_ticks():
    messages, waves = both(
        "waves", n_agents=60, arrival="right_end", sequential=True, arrival_interval=50.0, rng=0
    )
    assert waves.time == messages.time and waves.steps == messages.steps
    assert messages.steps >= messages.time - 1  # every tick due is counted, run or skipped
    assert waves.event_loop.ticks_run <= 5 * 60, "a few ticks per join, not one per time unit"


def test_offsets_are_written_back_when_looked_at():
    reference = FormationModel(n_agents=12, arrival="random", sequential=True, rng=4)
    reference.run_to_rest()
    model = FormationModel(n_agents=12, arrival="random", sequential=True, rng=4, engine="waves")
    model.run_until(reference.time + 5.0)  # Mesa's own loop: nobody reads an offset
    assert model.engine.owns, "the bulk state stays in the arrays until someone looks"
    offsets = {a.unique_id: tuple(a.offset) for a in model.members}
    assert not model.engine.owns
    assert offsets == {a.unique_id: tuple(a.offset) for a in reference.members}


@pytest.mark.parametrize("formation", FORMATIONS)
def test_place_of_reads_side_and_hops_from_the_chain(formation):
    reference = FormationModel(n_agents=25, formation=formation, sequential=True, rng=6)
    reference.run_to_rest()
    model = FormationModel(n_agents=25, formation=formation, sequential=True, rng=6, engine="waves")
    model.run_until(reference.time + 5.0)
    places = {a.unique_id: model.engine.place_of(a) for a in model.members}
    assert places == chain_positions(model.snapshot())
    assert not model.engine.owns, "snapshot() looked at the offsets: the arrays were released"
    assert model.engine.place_of(model.leader_agent) == ("leader", 0), "released: the links"


@pytest.mark.parametrize(
    ("params", "named"),
    [
        ({"engine": "bulk"}, "engine 'bulk'"),
        ({"engine": "waves", "latency_model": "uniform"}, "latency_model 'uniform'"),
        ({"engine": "waves", "latency_model": "exponential"}, "latency_model 'exponential'"),
        ({"engine": "waves", "timed_moves": True, "formation_velocity": 1.0}, "timed_moves"),
        ({"engine": "waves", "trace": True}, "trace=True"),
    ],
)
def test_bad_engine_combinations_are_refused_in_one_line(params, named):
    with pytest.raises(ValueError, match=named) as info:
        FormationModel(n_agents=3, **params)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("call", ["arrive_now", "order_switch"])
def test_outside_calls_during_an_applied_join_are_refused(call):
    model = FormationModel(n_agents=2, arrival="leader", arrival_interval=5.0, engine="waves")
    model.run_for(5.5)  # the join at t=5 is applied, its last message is due at t=8
    assert model.engine.busy
    with pytest.raises(ValueError, match="engine 'waves' has a join in flight") as info:
        model.arrive_now("leader") if call == "arrive_now" else model.order_switch("line")
    assert "\n" not in str(info.value)


def test_the_wave_engine_refuses_non_scripted_modes():
    from model.engine.engines import check_engine
    from model.engine.waves import WaveEngine

    assert check_engine("waves", "constant", False, False) is WaveEngine
    with pytest.raises(ValueError, match="engine 'waves' with mode 'spatial'"):
        check_engine("waves", "constant", False, False, mode="spatial")
