"""The seams of model/ as its users and the explorer use them (found by an outside review).

Each test replays what a user or a tool does through a public seam: the engine strategy, the
one definition of rest, the network the explorer swaps in, a deep copy, positional keywords.
"""

from __future__ import annotations

import copy
from itertools import pairwise

import numpy as np
import pytest

from model import FormationModel, invariants
from model.params import check_value
from model.protocol.agents import FormationAgent


def test_the_wave_engine_fills_its_arrays_once_for_a_run_of_quiet_joins():
    # (building each newcomer used to write the arrays back: every join reloaded the chain,
    # n = 4,000 took 15 s instead of 0.8 s)
    model = FormationModel(
        n_agents=60, arrival="right_end", arrival_interval=1.0, sequential=True,
        engine="waves", rng=0,
    )  # fmt: skip
    model.run_until(400.0)
    assert model.engine.episodes > 20
    assert model.engine.store.loads == 1


def test_a_plain_agent_discovered_under_waves_lands_where_messages_put_it():
    placed = {}
    for engine in ("messages", "waves"):
        model = FormationModel(
            n_agents=5, arrival="right_end", arrival_interval=0.0, engine=engine, rng=0
        )
        model.run_to_rest()
        for _ in range(2):
            model.discover(FormationAgent(model, np.array([5.0, 5.0])), model.leader_agent)
            model.running = True
            model.run_to_rest()
        snap = model.snapshot()
        assert snap["at_rest"] and invariants.violations(snap) == []
        placed[engine] = [(a["id"], a["role"], a["pos"]) for a in snap["agents"]]
    assert placed["waves"] == placed["messages"]


def test_the_network_put_in_place_of_the_model_s_is_the_one_rest_asks():
    model = FormationModel(n_agents=3, rng=0)
    model.run_to_rest()

    class Busy:  # a network with a message in flight
        idle = False
        last_delivery = 0.0

    model.network = Busy()
    assert not model.at_rest() and not model.quiescent()
    assert model.unrest() == "messages in flight"


def test_with_a_switch_order_waiting_and_events_to_come_the_script_is_named_first():
    events = [{"t": 0, "arrive": "leader"} for _ in range(7)]
    events += [{"t": 100, "fail": "leader"}, {"t": 300, "arrive": "leader"}]
    model = FormationModel(events=events, formation="wedge", rng=1)
    model.run_until(100.0)
    model.order_switch("line")  # the leader has failed: the order waits for the heal
    assert model.timeline.orders
    assert model.unrest() == "scripted events still to come"


def test_a_run_that_is_not_at_rest_always_says_why():
    model = FormationModel(mode="spatial", n_agents=3, latency=0.01, rng=0)
    t = 0.0
    while t < 60.0 and not model.at_rest():
        t += 0.01
        model.run_until(t)
        if not model.at_rest():
            why = model.snapshot()["not_at_rest"]
            assert isinstance(why, str) and why, f"t={model.time:g}: at_rest false, no reason"
    assert model.at_rest()


def test_a_deep_copy_runs_to_rest_as_the_original_does():
    original = FormationModel(n_agents=5, rng=0)
    clone = copy.deepcopy(original)
    assert clone.run_to_rest() == original.run_to_rest()


def test_positional_values_follow_the_table_s_order():
    by_position = FormationModel(6, "line", rng=3).run_to_rest()
    assert by_position == FormationModel(n_agents=6, formation="line", rng=3).run_to_rest()
    with pytest.raises(ValueError, match=r"^n_agents given both by position and as a keyword"):
        FormationModel(6, n_agents=7)


@pytest.mark.parametrize("where", ["table", "model"])
def test_a_negative_seed_is_a_one_line_error_naming_it(where):
    with pytest.raises(ValueError, match=r"^rng -1: expected a non-negative integer seed") as info:
        check_value("rng", -1) if where == "table" else FormationModel(rng=-1)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("formation", ["wedge", "line", "column"])
def test_sequential_arrivals_with_timed_moves_come_once_the_moves_end(formation):
    # (the next arrival waited for a delivery or a script event that never came: the run
    # stalled with "scripted events still to come"; found by the baselines work)
    model = FormationModel(
        n_agents=8, formation=formation, sequential=True, timed_moves=True,
        formation_velocity=1.0, arrival_interval=1.0, rng=0,
    )  # fmt: skip
    snap = model.run_to_rest()
    assert snap["at_rest"] and len(snap["agents"]) == 8
    assert invariants.violations(snap) == []
    arrivals = sorted(j["arrival_time"] for j in snap["joins"])
    assert all(b > a for a, b in pairwise(arrivals))
