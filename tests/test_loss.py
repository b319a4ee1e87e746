"""Message loss: lost transmissions and acks are resent (stop-and-wait per link), links stay
first-in first-out, every wave completes, and a loss of 0 changes nothing."""

from __future__ import annotations

import json
from collections import defaultdict

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model import FormationModel, invariants

BUSY = {"n_agents": 24, "arrival_interval": 0.0, "switches": ["column@300", "wedge@600"]}


@pytest.mark.parametrize("loss", [-0.1, 0.5, 0.7, float("nan"), "0.1", True])
def test_a_loss_outside_0_to_one_half_is_a_one_line_value_error(loss):
    with pytest.raises(ValueError, match=r"loss .*: expected a probability >= 0 and < 0.5"):
        FormationModel(n_agents=3, loss=loss)


def test_no_loss_draws_nothing_more_and_gives_the_same_snapshot_as_before():
    plain = FormationModel(rng=4, latency_model="exponential", **BUSY).run_to_rest()
    zero = FormationModel(rng=4, latency_model="exponential", loss=0.0, **BUSY).run_to_rest()
    assert json.dumps(plain, sort_keys=True) == json.dumps(zero, sort_keys=True)
    assert plain["metrics"]["resends"] == plain["metrics"]["acks"] == 0


def test_with_constant_latency_every_resend_answers_one_lost_transmission():
    # the round trip (2 latencies) is shorter than the resend timeout (3): no spurious resend
    model = FormationModel(rng=1, loss=0.05, **BUSY)
    snap = model.run_to_rest()
    assert invariants.violations(snap) == []
    links = model.network.reliable
    assert snap["metrics"]["resends"] == links.lost > 0
    # one ack for every copy that arrives: every message once, plus the copies resent after
    # a lost ack
    assert snap["metrics"]["acks"] >= snap["metrics"]["messages_total"]
    assert (
        snap["metrics"]["time_to_rest"]
        > FormationModel(rng=1, **BUSY).run_to_rest()["metrics"]["time_to_rest"]
    )


def test_links_stay_first_in_first_out_under_loss():
    model = FormationModel(rng=2, loss=0.3, latency_model="exponential", trace=True, **BUSY)
    snap = model.run_to_rest()
    assert invariants.violations(snap) == []
    by_link = defaultdict(list)
    for record in model.network.trace:
        by_link[(record["from"], record["to"])].append(record["due"])
    for dues in by_link.values():
        assert dues == sorted(dues) and len(set(dues)) == len(dues)


def test_the_same_seed_and_loss_give_the_same_snapshot():
    runs = [
        FormationModel(rng=9, loss=0.05, latency_model="uniform", failures=2, **BUSY).run_to_rest()
        for _ in range(2)
    ]
    assert json.dumps(runs[0], sort_keys=True) == json.dumps(runs[1], sort_keys=True)
    assert runs[0]["metrics"]["resends"] > 0


SELECTOR = st.sampled_from(["leader", "left_end", "right_end", "random"])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    formation=st.sampled_from(["wedge", "line", "column"]),
    arrivals=st.lists(
        st.tuples(st.sampled_from([0.0, 0.0, 0.5, 3.0, 20.0]), SELECTOR), max_size=30
    ),
    switch=st.sampled_from([None, "line", "wedge", "column"]),
    loss=st.floats(0.0, 0.05),
    latency_model=st.sampled_from(["constant", "uniform", "exponential"]),
    seed=st.integers(0, 2**31 - 1),
)
def test_loss_up_to_5_percent_still_ends_valid(
    formation, arrivals, switch, loss, latency_model, seed
):
    events, t = [], 0.0
    for gap, who in arrivals:
        t += gap
        events.append({"t": t, "arrive": who})
    if switch is not None and switch != formation:
        events.append({"t": t / 2, "switch": switch})
    model = FormationModel(
        events=events, formation=formation, loss=loss, latency_model=latency_model, rng=seed
    )
    snap = model.run_to_rest()
    assert invariants.violations(snap) == []
    assert snap["metrics"]["joins"] == len(arrivals)
