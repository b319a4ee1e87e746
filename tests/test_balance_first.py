"""A leader freed from a splice starts a due balance before the newcomers it kept
(`balance_first`, docs/protocol.md section 10): in a rush of arrivals it otherwise never
balances and one side takes nearly every newcomer."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from batch.execute import side_meter
from model import FormationModel, invariants


def rush(balance_first: bool | None) -> tuple[FormationModel, int, dict]:
    """The spatial line of 60 agents, seed 17: its leader splices newcomers at every tick."""
    model = FormationModel(
        n_agents=60, mode="spatial", formation="line", rng=17, balance_first=balance_first
    )
    worst = side_meter(model)
    snap = model.run_to_rest()
    return model, worst[0], snap


def test_in_a_rush_the_leader_balances_before_the_newcomers_it_kept():
    _, kept_first, before = rush(False)
    _, balanced_first, after = rush(True)
    assert kept_first >= 40  # measured 47: nearly every newcomer on one side
    assert balanced_first <= 12  # measured 6
    for snap in (before, after):
        assert snap["at_rest"] and invariants.violations(snap) == []
        assert sum(a["role"] != "free" for a in snap["agents"]) == 60


@pytest.mark.parametrize(
    ("keywords", "on"),
    [
        ({"mode": "spatial", "n_agents": 60}, True),
        ({"mode": "spatial", "n_agents": 11}, False),
        ({"n_agents": 60}, False),
        ({"mode": "spatial", "n_agents": 60, "balance_first": False}, False),
        ({"n_agents": 60, "balance_first": True}, True),
    ],
)
def test_it_is_on_by_default_in_spatial_mode_beyond_11_agents_and_a_value_given_wins(keywords, on):
    assert FormationModel(formation="wedge", rng=0, **keywords).controller.balance_first is on


def test_a_value_that_is_no_boolean_is_refused_in_one_line():
    with pytest.raises(ValueError, match=r"^balance_first 'yes': expected true, false or None$"):
        FormationModel(balance_first="yes")


def test_the_compiled_engine_refuses_it_in_one_line():
    with pytest.raises(ValueError, match="balance_first=True") as info:
        FormationModel(n_agents=8, engine="compiled", balance_first=True)
    assert "\n" not in str(info.value)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(2, 80),
    st.sampled_from(["wedge", "line", "column"]),
    st.sampled_from(["random", "leader", "left_end", "right_end", "alternate_ends"]),
    st.floats(0.0, 3.0),
    st.sampled_from(["constant", "uniform", "exponential"]),
    st.integers(0, 2**16),
)
def test_concurrent_arrivals_with_balance_first_come_to_rest_valid(
    n, shape, arrival, interval, latency_model, seed
):
    model = FormationModel(
        n_agents=n, formation=shape, arrival=arrival, arrival_interval=interval,
        latency_model=latency_model, rng=seed, balance_first=True,
    )  # fmt: skip
    snap = model.run_to_rest()
    assert snap["at_rest"] and invariants.violations(snap) == []
    assert len(model.members) == n
