"""Hypothesis: any arrival order, timing, latency and switch sequence comes to rest valid,
and the same parameters and seed give the same snapshot bit for bit."""

from __future__ import annotations

import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import GAPS, scripts

from model import FORMATIONS, FormationModel, invariants

PROFILE = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@PROFILE
@given(scenario=scripts(), seed=st.integers(0, 2**31 - 1))
def test_every_scenario_comes_to_rest_with_no_invariant_violated(scenario, seed):
    snapshot = FormationModel(rng=seed, **scenario).run_to_rest()
    assert invariants.violations(snapshot) == []
    arrivals = sum(1 for e in scenario["events"] if "arrive" in e)
    assert snapshot["metrics"]["joins"] == arrivals


@PROFILE
@given(
    n=st.integers(1, 60),
    formation=st.sampled_from(FORMATIONS),
    arrival=st.sampled_from(["random", "leader", "left_end", "right_end", "alternate_ends"]),
    interval=GAPS,
    switches=st.lists(st.sampled_from(FORMATIONS), max_size=4),
    seed=st.integers(0, 2**31 - 1),
)
def test_generated_scenarios_with_switch_scripts_stay_valid(
    n, formation, arrival, interval, switches, seed
):
    script, current, t = [], formation, 0.0
    for target in switches:
        t += 15.0
        if target != current:
            script.append(f"{target}@{t}")
            current = target
    model = FormationModel(
        n_agents=n,
        formation=formation,
        arrival=arrival,
        arrival_interval=interval,
        switches=script,
        latency_model="uniform",
        rng=seed,
    )
    snapshot = model.run_to_rest()
    assert invariants.violations(snapshot) == []
    assert snapshot["formation"] == current


@settings(max_examples=30, deadline=None)
@given(scenario=scripts(arrivals=(0, 40)), seed=st.integers(0, 2**31 - 1))
def test_the_same_seed_gives_the_same_snapshot(scenario, seed):
    first = FormationModel(rng=seed, **scenario).run_to_rest()
    second = FormationModel(rng=seed, **scenario).run_to_rest()
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)


def test_different_seeds_give_different_random_arrivals():
    a = FormationModel(n_agents=20, arrival="random", rng=1).run_to_rest()
    b = FormationModel(n_agents=20, arrival="random", rng=2).run_to_rest()
    assert [j["met_role"] for j in a["joins"]] != [j["met_role"] for j in b["joins"]]
