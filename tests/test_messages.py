"""Message counts of sequential joins, balances and switches match docs/protocol.md."""

from __future__ import annotations

import itertools
from collections import Counter

import pytest
from helpers import run_valid

from model import ARRIVAL_POLICIES, FormationModel


def by_cause(model: FormationModel) -> dict[tuple[str, int], Counter]:
    """Messages per cause and signal, from the model's message trace."""
    out: dict[tuple[str, int], Counter] = {}
    for m in model.network.trace:
        out.setdefault(tuple(m["cause"]), Counter())[m["signal"]] += 1
    return out


def sequential(n: int, formation: str, policy: str, seed: int = 0) -> FormationModel:
    """Arrivals one at a time: each waits until the formation is at rest."""
    return FormationModel(
        n_agents=n,
        formation=formation,
        arrival=policy,
        arrival_interval=1.0,
        sequential=True,
        trace=True,
        rng=seed,
    )


@pytest.mark.parametrize("n", [8, 64])
@pytest.mark.parametrize("formation", ["wedge", "line", "column"])
@pytest.mark.parametrize("policy", ARRIVAL_POLICIES)
def test_a_join_into_m_members_costs_m_plus_2_plus_2_if_a_link_is_split(n, formation, policy):
    model = sequential(n, formation, policy)
    snap = run_valid(model)
    causes = by_cause(model)
    for k, join in enumerate(snap["joins"]):
        signals = causes[("join", k)]
        m = join["size_before"]
        split = signals["Split"]
        assert split in (0, 1) and signals["Split-ack"] == split
        waves = sum(signals[s] for s in ("L-forward", "R-forward", "L-move", "R-move"))
        assert waves == m, "each member hears exactly one wave of the join"
        assert signals["Count"] == 0, "no late counts without concurrency"
        assert join["messages"] == m + 2 + 2 * split


@pytest.mark.parametrize("n", [8, 64])
@pytest.mark.parametrize("formation", ["wedge", "line"])
@pytest.mark.parametrize("policy", ["leader", "left_end", "right_end", "random"])
def test_a_balance_costs_the_heavy_side_in_a_wedge_and_five_messages_in_a_line(
    n, formation, policy
):
    model = sequential(n, formation, policy)
    snap = run_valid(model)
    causes = by_cause(model)
    balanced = [j for j in snap["joins"] if j["balanced"]]
    assert len(balanced) == snap["metrics"]["balance_maneuvers"]
    for b, join in enumerate(balanced):
        followers = join["size_before"]  # members after the join, less the leader
        heavy, light = (followers + 2) // 2, (followers - 2) // 2
        signals = causes[("balance", b)]
        wave = heavy if formation == "wedge" else 1
        lr_updates = 1 + (heavy >= 2)
        updates = (light >= 1) + (heavy >= 3)
        assert sum(signals.values()) == wave + lr_updates + updates, (b, signals)


@pytest.mark.parametrize("n", [8, 64])
@pytest.mark.parametrize(
    ("source", "target", "per_follower"),
    [
        ("wedge", "line", 3),
        ("line", "wedge", 3),
        ("wedge", "column", 3),
        ("line", "column", 3),
        ("column", "wedge", 4),
        ("column", "line", 4),
    ],
)
def test_a_switch_costs_three_messages_per_follower_four_leaving_a_column(
    n, source, target, per_follower
):
    model = sequential(n, source, "random")
    run_valid(model)
    model.order_switch(target)
    run_valid(model)
    signals = by_cause(model)[("switch", 0)]
    assert sum(signals.values()) == per_follower * (n - 1), signals
    assert signals["Hold"] == signals["Held"] == n - 1


def test_metrics_count_every_message_once():
    model = FormationModel(n_agents=30, arrival_interval=0.0, latency_model="uniform", rng=2)
    model.network.trace = []
    snap = run_valid(model)
    trace = model.network.trace
    assert snap["metrics"]["messages_total"] == len(trace)
    assert sum(snap["metrics"]["messages_by_signal"].values()) == len(trace)
    per_agent = Counter(m["to"] for m in trace)
    assert snap["metrics"]["max_messages_per_agent"] == max(per_agent.values())


def test_sequential_arrivals_wait_for_rest_like_widely_spaced_ones():
    quick = FormationModel(n_agents=20, arrival="leader", sequential=True, rng=4).run_to_rest()
    spaced = FormationModel(n_agents=20, arrival="leader", arrival_interval=80.0, rng=4)
    slow = spaced.run_to_rest()
    assert quick["metrics"]["messages_by_signal"] == slow["metrics"]["messages_by_signal"]
    assert quick["metrics"]["time_to_rest"] < slow["metrics"]["time_to_rest"]
    gaps = [b["arrival_time"] - a["time"] for a, b in itertools.pairwise(quick["joins"])]
    assert min(gaps) > 0, "no arrival before the previous join settled"
