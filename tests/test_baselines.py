"""The baselines of Table 4.1 (docs/baselines.md): every run comes to rest, passes the at-rest
invariants that apply to its shape, and its message counts match the method's formulas."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from model import FormationModel
from model.protocol.baselines import violations
from model.protocol.baselines.assigned import assign, slot_sets
from model.protocol.baselines.common import slot_offset
from model.protocol.baselines.friends import rank_neighbours, rank_slot
from model.protocol.state import Formation

PROFILE = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
METHODS = ("assigned", "friends", "templates")
POLICIES = ("random", "leader", "left_end", "right_end", "alternate_ends")
FORMATIONS = ("wedge", "line", "column")


def runs(protocol: str | None = None, sequential: bool | None = None) -> st.SearchStrategy:
    """Keywords of a run of a baseline: size, shape, arrival policy and timing, latency, loss."""
    return st.fixed_dictionaries(
        {
            "protocol": st.sampled_from(METHODS) if protocol is None else st.just(protocol),
            "n_agents": st.integers(1, 40),
            "formation": st.sampled_from(FORMATIONS),
            "arrival": st.sampled_from(POLICIES),
            "sequential": st.booleans() if sequential is None else st.just(sequential),
            "arrival_interval": st.sampled_from([0.0, 0.3, 1.0, 5.0]),
            "latency_model": st.sampled_from(["constant", "uniform", "exponential"]),
            "loss": st.sampled_from([0.0, 0.0, 0.1]),
            "rng": st.integers(0, 2**16),
        }
    )


def run(kwargs: dict) -> tuple[FormationModel, dict]:
    model = FormationModel(**kwargs)
    return model, model.run_to_rest()


def by_signal(snap: dict, name: str) -> int:
    return snap["metrics"]["messages_by_signal"].get(name, 0)


@PROFILE
@given(runs())
def test_every_run_comes_to_rest_and_passes_the_invariants_that_apply(kwargs):
    _, snap = run(kwargs)
    assert snap["at_rest"], snap.get("not_at_rest")
    assert violations(snap, kwargs["protocol"]) == []
    assert snap["metrics"]["joins"] == kwargs["n_agents"] - 1
    if kwargs["protocol"] != "templates" and kwargs["formation"] != "column":  # even sides
        roles = [a["role"] for a in snap["agents"]]
        assert abs(roles.count("left_follower") - roles.count("right_follower")) <= 1


def assigns_from_the_rules(snap: dict, formation: str) -> int:
    """Assigns of an assembly by the book, whatever the timing: each newcomer its slot, and the
    old end of the side it joins its new outer neighbour (no placed member changes slot)."""
    roles = [a["role"] for a in snap["agents"]]
    if formation == "column":
        sides = [roles.count("right_follower") + roles.count("left_follower")]
    else:
        sides = [roles.count("left_follower"), roles.count("right_follower")]
    return sum(sides) + sum(max(c - 1, 0) for c in sides)


@PROFILE
@given(runs("assigned"))
def test_assigned_sends_no_query_and_moves_no_placed_member(kwargs):
    # issue 31: the leader's book holds every slot it gave; no position poll per arrival
    model, snap = run(kwargs)
    joins = snap["joins"]
    assert by_signal(snap, "Join request") == len(joins)
    assert by_signal(snap, "Join forward") == sum(j["met_role"] != "leader" for j in joins)
    assert by_signal(snap, "Position reply") == by_signal(snap, "Coordinator") == 0
    assert model.controller.moves == 0
    assert by_signal(snap, "Assign") == assigns_from_the_rules(snap, kwargs["formation"])


@PROFILE
@given(runs("assigned", sequential=True))
def test_assigned_joins_one_at_a_time_cost_the_formula(kwargs):
    kwargs.update(latency_model="constant", loss=0.0)
    model, snap = run(kwargs)
    assert model.controller.moves == 0  # least travel moves only the newcomer
    sides = {"left": 0, "right": 0}
    for j in snap["joins"]:
        side = "right" if kwargs["formation"] == "column" else j["side"]
        updated = 1 + (sides[side] > 0)  # the newcomer, and the old end of its side
        forward = j["met_role"] != "leader"
        assert j["messages"] == 1 + forward + updated  # O(1): no term in m
        sides[side] += 1


@PROFILE
@given(runs("friends"))
def test_friends_build_their_lists_from_the_heartbeats_they_hear(kwargs):
    # issue 31: a newcomer's heartbeat is one transmission heard by the k agents present, each
    # answers with its own; no list from the conductor (it broadcasts switches and heals only)
    model, snap = run(kwargs)
    n = kwargs["n_agents"]
    assert by_signal(snap, "Heartbeat") == n * (n - 1)  # the k-th newcomer's k, and k answers
    assert by_signal(snap, "Id list") == 0
    assert sum(model.controller.shared.values()) == sum(max(k - 1, 0) for k in range(1, n))
    if kwargs["sequential"]:
        for j in snap["joins"]:
            assert j["messages"] == 2 * j["size_before"]


@PROFILE
@given(runs("templates"))
def test_templates_walk_to_the_end_of_the_side(kwargs):
    _, snap = run(kwargs)
    for j in snap["joins"]:
        # request, one hop per member between the one met and the end, the attach answer
        assert j["messages"] == 2 + (j["hops"] - 1 - j["met_index"])
    assert by_signal(snap, "Attach request") == by_signal(snap, "Attach") == len(snap["joins"])


@settings(max_examples=20, deadline=None)
@given(
    st.sampled_from(["assigned", "friends"]),
    st.sampled_from(FORMATIONS),
    st.sampled_from(FORMATIONS),
    st.integers(2, 30),
    st.integers(0, 1000),
)
def test_a_switch_costs_the_formula(protocol, start, target, n, seed):
    if start == target:
        return
    model = FormationModel(
        n_agents=n, formation=start, sequential=True, arrival_interval=1.0, rng=seed,
        protocol=protocol,
    )  # fmt: skip
    model.run_to_rest()
    before = model.network.total
    model.order_switch(target)
    snap = model.run_to_rest()
    assert snap["formation"] == target and violations(snap, protocol) == []
    cost = model.network.total - before
    assert cost == n - 1  # an Assign (a list) to every follower, no query
    assert model.network.by_cause[("switch", 0)] == cost


@pytest.mark.parametrize(
    ("kwargs", "says"),
    [
        ({"protocol": "templates", "switches": ["line@10"]}, "templates cannot switch"),
        ({"protocol": "assigned", "engine": "waves"}, "assigned runs on the message engine"),
        ({"protocol": "templates", "failures": 1}, "templates has no heal"),
        ({"protocol": "templates", "leaves": 1}, "templates has no heal"),
        ({"protocol": "bully"}, "protocol 'bully': expected one of thesis, assigned"),
    ],
)
def test_a_keyword_a_method_cannot_honour_is_refused_in_one_line(kwargs, says):
    with pytest.raises(ValueError, match=says) as info:
        FormationModel(n_agents=5, **kwargs)
    assert "\n" not in str(info.value)


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(FORMATIONS),
    st.lists(st.tuples(st.floats(-6, 6), st.floats(-6, 6)), min_size=1, max_size=6),
)
def test_the_assignment_is_the_least_total_travel_over_balanced_slots(shape, points):
    formation = Formation(shape)
    slots, cost = assign(formation, points)
    best = math.inf
    for options in slot_sets(formation, len(points)):
        for perm in itertools.permutations(options):
            travel = sum(
                math.dist(p, slot_offset(formation, s)) for p, s in zip(points, perm, strict=True)
            )
            best = min(best, travel)
    assert cost == pytest.approx(best, abs=1e-9)
    sides = [s[0] for s in slots]
    if formation is not Formation.COLUMN:
        assert abs(sides.count("left") - sides.count("right")) <= 1
    assert len(set(slots)) == len(slots)


@given(st.sampled_from(FORMATIONS), st.integers(1, 60))
def test_id_ranks_give_one_chain_of_distinct_slots(shape, size):
    formation = Formation(shape)
    slots = [rank_slot(formation, r) for r in range(size)]
    assert len(set(slots)) == size
    links = [rank_neighbours(formation, r, size) for r in range(size)]
    for r, (left, right) in enumerate(links):  # a link one way is a link back
        assert left is None or links[left][1] == r
        assert right is None or links[right][0] == r
    offsets = np.array([slot_offset(formation, s) for s in slots])
    assert np.unique(offsets, axis=0).shape[0] == size


def test_the_baselines_sweep_leaves_out_what_a_method_cannot_run():
    from batch.sweep import load_sweep, resolve_sweep

    sweep = load_sweep(resolve_sweep("baselines"))
    points = [p for p, _ in sweep.combinations()]
    assert {p["protocol"] for p in points} == {"thesis", "assigned", "friends", "templates"}
    assert max(p["n_agents"] for p in points if p["protocol"] != "thesis") == 512
    beyond = [p for p in points if p["n_agents"] > 512]  # the thesis's, on the wave engine
    assert beyond and all(p["protocol"] == "thesis" and p["engine"] == "waves" for p in beyond)
    assert not [p for p in points if p["protocol"] == "templates" and p["switches"]]
    assert not [p for p in points if p["loss"] and (p["switches"] or p["arrival"] != "random")]
    assert {p["arrival"] for p in points if p["switches"]} == {"random"}


def test_templates_refuses_a_switch_ordered_at_run_time_and_stays_at_rest():
    model = FormationModel(n_agents=6, protocol="templates", rng=3)
    model.run_to_rest()
    with pytest.raises(ValueError, match="templates cannot switch") as info:
        model.order_switch("line")
    assert "\n" not in str(info.value)
    snap = model.run_to_rest()
    assert snap["formation"] == "wedge" and violations(snap, "templates") == []


@settings(max_examples=30, deadline=None)
@given(
    st.sampled_from(["assigned", "friends"]),
    st.sampled_from(FORMATIONS),
    st.integers(3, 24),
    st.integers(1, 3),
    st.sampled_from(["random", "leader", "left_end", "right_end"]),
    st.sampled_from(["constant", "uniform"]),
    st.integers(0, 2**16),
)
# a follower that keeps its link to the failed leader until the repair arrives was told of
# the silence again at the next beacon instant: a second report (1 -> 2, 8 -> 16 messages)
@example("friends", "wedge", 3, 1, "random", "constant", 0)
@example("assigned", "wedge", 4, 1, "random", "constant", 0)
def test_a_failure_heals_to_a_valid_formation_at_its_cost(
    protocol, shape, n, failures, target, latency_model, seed
):
    failures = min(failures, n - 2)
    if failures < 1:
        return
    model = FormationModel(
        n_agents=n, formation=shape, arrival_interval=2.0, latency_model=latency_model,
        failures=failures, fail_target=target, rng=seed, protocol=protocol,
    )  # fmt: skip
    snap = model.run_to_rest()
    assert snap["at_rest"] and violations(snap, protocol) == []
    heals = snap["heals"]
    assert len(heals) == failures and all(h["valid"] for h in heals)
    leaders = [h for h in heals if h["role"] == "leader"]
    if protocol == "assigned":
        # issue 31: the highest id succeeds a failed leader, no election; it asks every member
        # but itself for the slot it holds (a Coordinator and a Position reply each): O(m)
        assert model.controller.takeovers == len(leaders)
        queries = sum(h["size_before"] - 2 for h in leaders)
        assert by_signal(snap, "Coordinator") == by_signal(snap, "Position reply") == queries
        moves = model.controller.moves
        assert moves <= 3 * failures  # the heir to the origin, its slot filled, one rebalance
        for h in heals:  # reports, the roster's answers (a leader's heal), the assigns
            m = h["size_before"]
            asked = 2 * (m - 2) if h["role"] == "leader" else 0
            assert asked <= h["messages"] <= 2 + asked + 2 + 5 * moves
    else:
        for h in heals:  # up to two reports, then the list to all m - 2 but the conductor
            m = h["size_before"]
            low = m - 2
            assert low <= h["messages"] <= (low if h["role"] == "leader" else low + 2)


TINY_SWEEP = """
description = "a tiny baselines sweep"
seeds = 2
[parameters]
protocol = ["thesis", "assigned", "friends", "templates"]
n_agents = [4, 6, 8]
arrival = ["random", "right_end"]
sequential = [true, false]
arrival_interval = 1.0
switches = [[], ["line@100000"]]
failures = [0, 1]
[[exclude]]
sequential = false
arrival = "right_end"
[[exclude]]
sequential = false
switches = ["line@100000"]
[[exclude]]
sequential = false
failures = 1
[[exclude]]
protocol = "templates"
switches = ["line@100000"]
[[exclude]]
protocol = "templates"
failures = 1
[[exclude]]
switches = ["line@100000"]
failures = 1
"""


def test_the_measured_table_is_the_runs_means(tmp_path):
    from analysis import table41
    from analysis.load import load
    from analysis.render import to_markdown
    from batch.runner import run_sweep
    from batch.sweep import parse_sweep

    sweep = parse_sweep(TINY_SWEEP, "tiny")
    outcome = run_sweep(sweep, str(tmp_path / "out"), workers=1, progress=False)
    assert outcome.failed == 0
    results = load(tmp_path / "out")
    runs = results.runs
    assert table41.regimes(runs) == [True, False]
    for sequential in (True, False):
        table = table41.measured_table(runs, sequential=sequential)
        plain = runs[
            (runs["switches"] == "") & (runs["failures"] == 0) & (runs["arrival"] == "random")
            & (runs["sequential"] == sequential)
        ]  # fmt: skip
        for method in ("thesis", "assigned", "friends", "templates"):
            row = table[table["method"] == method].iloc[0]
            mine = plain[(plain["protocol"] == method) & (plain["n_agents"] == 8)]
            for column, title, _ in table41.QUANTITIES[1:]:
                assert row[f"{title} at n = 8"] == round(mine[column].mean(), 1), column
    table = table41.measured_table(runs)
    assert table.loc[table["method"] == "templates", "switch cost at n = 8"].item() == (
        "cannot switch"
    )
    friends = runs[(runs["protocol"] == "friends") & (runs["switches"] != "")]
    assert (friends["switch_messages"] == friends["n_agents"] - 1).all()  # its formula
    heals = table41.heal_table(runs)
    assert set(heals["method"]) == {"thesis", "assigned", "friends"}
    lines = table41.verdict(runs)
    assert lines[-1].startswith("Where the thesis's protocol loses: ")
    assert any(line.startswith("Concurrent arrivals") for line in lines)
    text = to_markdown(table41.blocks(results, tmp_path))
    assert "## Table 4.1, measured" in text and "cost to heal" in text
    assert "re-implementations from the thesis's summaries" in text
    assert (tmp_path / "table41_messages_per_join.png").exists()
    assert (tmp_path / "table41_time_to_rest_concurrent.png").exists()
    thesis = table41.thesis_only(results).runs
    assert thesis["protocol"].eq("thesis").all() and thesis["sequential"].all()


@settings(max_examples=25, deadline=None)
@given(
    runs(sequential=False),  # (sequential with timed moves stalls the thesis's runs too)
    st.sampled_from([(0.5, False), (0.5, True), (2.0, True)]),
    st.sampled_from([0, 1]),
)
def test_a_moving_frame_and_timed_moves_change_no_outcome_but_time(kwargs, motion, failures):
    kwargs["formation_velocity"], kwargs["timed_moves"] = motion
    protocol = kwargs["protocol"]
    if failures and protocol != "templates" and kwargs["n_agents"] >= 3:
        kwargs.update(failures=1, loss=0.0, latency_model="constant")
    _, snap = run(kwargs)
    assert snap["at_rest"], snap.get("not_at_rest")
    assert violations(snap, protocol) == []
    assert all(h["valid"] for h in snap["heals"])


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(["assigned", "friends"]),
    st.sampled_from(FORMATIONS),
    st.integers(3, 24),
    st.integers(1, 3),
    st.sampled_from(["random", "leader", "left_end", "right_end"]),
    st.sampled_from(["constant", "uniform", "exponential"]),
    st.sampled_from([0.0, 0.1]),
    st.integers(0, 2**16),
)
def test_a_graceful_leave_costs_a_notice_and_the_heal(
    protocol, shape, n, leaves, target, latency_model, loss, seed
):
    leaves = min(leaves, n - 2)
    model = FormationModel(
        n_agents=n, formation=shape, arrival_interval=2.0, latency_model=latency_model,
        loss=loss, leaves=leaves, fail_target=target, rng=seed, protocol=protocol,
    )  # fmt: skip
    snap = model.run_to_rest()
    assert snap["at_rest"] and violations(snap, protocol) == []
    heals = snap["heals"]
    assert len(heals) == leaves and all(h["valid"] for h in heals)
    assert by_signal(snap, "Leave notice") + by_signal(snap, "Hand-over") == leaves
    for h in heals:  # the notice (or the hand-over), then the method's own heal
        m = h["size_before"]
        if protocol == "friends":
            assert h["messages"] == 1 + (m - 2)
        else:  # the book goes with the hand-over: no query, the assigns of the slots changed
            assert 1 <= h["messages"] <= 1 + 2 + 5 * model.controller.moves


@settings(max_examples=15, deadline=None)
@given(
    st.sampled_from(FORMATIONS),
    st.integers(3, 20),
    st.sampled_from(["random", "leader"]),
    st.sampled_from([(0.1, "uniform"), (0.0, "exponential"), (0.1, "exponential")]),
    st.integers(0, 2**16),
)
def test_assigned_heals_with_loss_and_unbounded_latency(shape, n, target, link, seed):
    # issue 31: no election timeout any more, so nothing to refuse
    loss, latency_model = link
    model = FormationModel(
        n_agents=n, formation=shape, arrival_interval=2.0, latency_model=latency_model,
        loss=loss, failures=1, fail_target=target, rng=seed, protocol="assigned",
    )  # fmt: skip
    snap = model.run_to_rest()
    assert snap["at_rest"] and violations(snap, "assigned") == []
    assert [h["valid"] for h in snap["heals"]] == [True]


@settings(max_examples=8, deadline=None)
@given(st.sampled_from(METHODS), st.integers(2, 12), st.integers(0, 2**16))
def test_the_baselines_assemble_in_spatial_mode(protocol, n, seed):
    # issue 31: free agents find the formation by the same beacons; each method joins its way
    model = FormationModel(n_agents=n, protocol=protocol, mode="spatial", rng=seed)
    snap = model.run_to_rest(max_time=20000)
    assert snap["at_rest"], snap.get("not_at_rest")
    assert violations(snap, protocol) == [] and snap["metrics"]["joins"] == n - 1


@given(
    st.integers(0, 6), st.integers(0, 6), st.floats(-8, 8), st.floats(-2, 10),
    st.sampled_from(["wedge", "line"]),
)  # fmt: skip
def test_templates_in_spatial_mode_heads_for_the_nearest_free_point(left, right, x, y, shape):
    from model.protocol.baselines.common import Note
    from model.world.geometry import ideal_slot

    model = FormationModel(n_agents=1, protocol="templates", mode="spatial", formation=shape)
    templates, leader = model.controller, model.controller.ledger.leader
    templates.ends.update(left=left, right=right)
    chosen = templates._side_for(leader, Note(position=(x, y)))
    far = {s: math.dist((x, y), ideal_slot(Formation(shape), s, k + 1))
           for s, k in (("left", left), ("right", right))}  # fmt: skip
    assert far[chosen] <= min(far.values())
