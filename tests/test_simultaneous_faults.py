"""Faults that strike together, or while the record of a join or a switch is being written, end
as one valid formation whose records say what really happened (issue 24).

Two adjacent members lost at one instant with short latency used to end stalled, or at rest
with a member linked to a gone one ("silently wrong"): the heal closed while a beacon instant
at which a member would notice was still due. A leader that bridged past one gone member to a
second one it had already taken for gone never noticed it again. A spatial member whose piece
dissolved while it was on a detour crashed the motion tick. A newcomer placed at a member that
had dissolved since its answer was recorded as a join into a formation of size 0.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_faults_anytime import one_formation

from benchmarks.fault_search import problems_of, scenario_of
from model import FormationModel, invariants


def adjacent_pair(shape_side: str, index: int) -> list[object]:
    """Two neighbours on a side: the follower at ``index`` and the one inside it."""
    inner = "leader" if index == 1 else {"side": shape_side, "index": index - 1}
    return [{"side": shape_side, "index": index}, inner]


def test_two_adjacent_followers_failing_together_at_short_latency():
    events = [{"t": 1.5, "arrive": "leader"}] * 4 + [
        {"t": 51, "fail": {"side": "left", "index": 2}},
        {"t": 51, "fail": {"side": "left", "index": 1}},
    ]
    scenario = {"formation": "wedge", "latency": 0.3, "events": events}
    one_formation(FormationModel.from_scenario(scenario, rng=0).run_to_rest())


def test_a_follower_and_the_leader_failing_together_leave_no_link_to_a_gone_member():
    events = [{"t": 1.5, "arrive": "leader"}] * 2 + [
        {"t": 51, "fail": {"side": "left", "index": 1}},
        {"t": 51, "fail": "leader"},
    ]
    scenario = {"formation": "wedge", "latency": 0.3, "beacon_period": 2.0,
                "beacon_timeout": 2.2, "events": events}  # fmt: skip
    one_formation(FormationModel.from_scenario(scenario, rng=0).run_to_rest())


def test_a_leader_that_bridges_onto_a_second_gone_member_notices_it():
    """The random search's seed 561: mid-switch, two adjacent right followers fail together;
    the leader ignored the outer one's notice (not yet its neighbour), then bridged onto it."""
    scenario, keywords = scenario_of(561)
    snap = FormationModel.from_scenario(scenario, rng=561, **keywords).run_to_rest()
    assert snap["at_rest"], snap.get("not_at_rest")
    one_formation(snap, "line")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    shape=st.sampled_from(("line", "column", "wedge")),
    arrivals=st.integers(2, 9),
    latency=st.sampled_from((0.05, 0.1, 0.3, 0.7, 1.0, 2.5)),
    period=st.sampled_from((0.1, 0.3, 0.7, 1.0, 2.0, 3.3)),
    stretch=st.floats(1.05, 3.0),
    kinds=st.tuples(st.sampled_from(("fail", "leave")), st.sampled_from(("fail", "leave"))),
    side=st.sampled_from(("left", "right")),
    index=st.integers(1, 4),
    reverse=st.booleans(),
    at=st.floats(0.0, 80.0),
    seed=st.integers(0, 2**16),
)
def test_two_adjacent_members_lost_at_one_instant_end_as_one_formation(
    shape, arrivals, latency, period, stretch, kinds, side, index, reverse, at, seed
):
    pair = adjacent_pair(side, index)
    if reverse:
        pair.reverse()
    events = [{"t": float(k // 3), "arrive": "random"} for k in range(arrivals)]
    events += [{"t": round(at, 3), kind: who} for kind, who in zip(kinds, pair, strict=True)]
    scenario = {
        "formation": shape,
        "latency": latency,
        "beacon_period": period,
        "beacon_timeout": round(period * stretch, 3) + 0.001,
        "events": sorted(events, key=lambda e: e["t"]),
    }
    snap = FormationModel.from_scenario(scenario, rng=seed).run_to_rest(time_limit=60)
    assert snap["at_rest"], snap.get("not_at_rest")
    one_formation(snap, shape)


@pytest.mark.parametrize("seed", [2, 3, 7, 11, 26, 34, 39, 59, 60, 62])
def test_seeds_of_the_random_search_end_valid(seed):
    """A few seeds of ``benchmarks/fault_search.py`` (all kinds of scenario), run as it does."""
    scenario, keywords = scenario_of(seed)
    snap = FormationModel.from_scenario(scenario, rng=seed, **keywords).run_to_rest(time_limit=60)
    assert snap["at_rest"] or snap.get("not_at_rest", "").startswith("out_of_range")
    if snap["at_rest"]:
        assert problems_of(snap) == []


# --- spatial mode: failures with loss -------------------------------------------------------

SPATIAL_CRASH = {
    "mode": "spatial", "n_agents": 10, "formation": "wedge", "heading": [-1, 1],
    "formation_velocity": 0.1, "searching_velocity": 0.6,
    "obstacles": [{"circle": [-12.828, 15.397, 1.977]}], "recovery_timeout": 30.0,
    "workspace": 10.0, "beacon_range": 40.0, "contact_range": 1.0, "loss": 0.1,
}  # fmt: skip


def test_a_member_whose_piece_dissolves_during_its_detour_stops_detouring():
    """It crashed the motion tick (its slot offset was gone: TypeError in Spatial._shift)."""
    model = FormationModel.from_scenario(SPATIAL_CRASH, rng=47069, failures=1, fail_target="leader")
    snap = model.run_to_rest()
    assert not invariants.violations(snap)
    assert any(not e["recovered"] for e in model.spatial.episodes)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(4, 9),
    loss=st.sampled_from((0.05, 0.1, 0.3)),
    target=st.sampled_from(("random", "leader", "left_end", "right_end")),
    obstacle=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_spatial_failures_with_loss_end_valid(n, loss, target, obstacle, seed):
    scenario = {**SPATIAL_CRASH, "n_agents": n, "loss": loss}
    if not obstacle:
        del scenario["obstacles"]
    model = FormationModel.from_scenario(scenario, rng=seed, failures=1, fail_target=target)
    snap = model.run_to_rest(time_limit=60)
    if snap["at_rest"]:
        assert problems_of(snap) == []
    else:
        assert snap["not_at_rest"].startswith("out_of_range")


# --- what the records say -------------------------------------------------------------------

VOID_JOIN = {
    "formation": "line",
    "beacon_timeout": 4.0,
    "events": [
        {"t": 0, "arrive": "left_end"},
        {"t": 0, "arrive": "leader"},
        {"t": 0.5, "fail": "left_end"},
        {"t": 5, "arrive": "random"},
    ],
}


def test_a_join_at_a_member_dissolved_since_its_answer_says_it_was_void():
    snap = FormationModel.from_scenario(VOID_JOIN, rng=0).run_to_rest()
    empty = [j for j in snap["joins"] if j["size_before"] == 0]
    assert empty, "the scenario no longer places a newcomer at a dissolved member"
    assert all(j.get("void") for j in empty)
    assert sum(1 for j in snap["joins"] if j.get("void")) == len(empty)
    one_formation(snap, "line")


def test_switch_orders_carried_out_by_a_reseed_are_reported_beside_the_waves():
    """A piece dissolves while two orders are given; the formation is founded again in the
    last ordered shape: the orders a reseed carried out are counted, and every order is."""
    events = [{"t": 0.0, "arrive": "leader"}, {"t": 0.0, "arrive": "leader"}]
    events += [{"t": 2.2, "fail": "leader"}, {"t": 2.2, "fail": "right_end"}]
    events += [{"t": 2.5, "switch": "line"}, {"t": 3.0, "switch": "column"}]
    scenario = {"formation": "wedge", "events": events}
    snap = FormationModel.from_scenario(scenario, rng=0).run_to_rest()
    m = snap["metrics"]
    assert m["switch_orders"] == 2
    assert m["switch_orders_by_reseed"] >= 1  # (this run founds the formation anew)
    assert m["switches"] + m["switch_orders_by_reseed"] == 2
    one_formation(snap, "column")
