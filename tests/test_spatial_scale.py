"""The spatial mode beyond the thesis's 11 agents (issue 25): n-dependent defaults that a
given value overrides, the drift and lost-agent rules, and the k-d tree search."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model import FormationModel, invariants
from model.modes.search import contacts, nearest_within, tree
from model.modes.spatial import MOTION_DT, scale


def spatial(**kw) -> FormationModel:
    """A spatial model of its defaults but for what is given."""
    return FormationModel(mode="spatial", **kw)


def test_defaults_grow_as_root_n_over_11_beyond_11_agents_and_a_given_value_wins():
    at_11, at_99 = spatial(n_agents=11).spatial.p, spatial(n_agents=99).spatial.p
    assert (at_11.workspace, at_11.beacon_range, at_11.drift) == (20.0, 30.0, "thesis")
    assert (at_99.workspace, at_99.beacon_range, at_99.drift) == (60.0, 90.0, "anchored")
    assert scale(3) == 1.0 and scale(44) == 2.0
    given_ = spatial(n_agents=99, workspace=20.0, beacon_range=30.0, drift="thesis").spatial.p
    assert (given_.workspace, given_.beacon_range, given_.drift) == (20.0, 30.0, "thesis")


@pytest.mark.parametrize("formation", ["wedge", "line", "column"])
def test_45_agents_assemble_with_the_defaults(formation):
    # Issue 25: with the 11-agent defaults the wedge stranded 2-5 of 45 agents in seeds 0-2.
    for seed in range(3):
        snap = spatial(n_agents=45, formation=formation, rng=seed).run_to_rest()
        assert snap["at_rest"] and invariants.violations(snap) == [], (formation, seed)
        assert snap["metrics"]["joins"] == 44


def test_the_thesis_rules_at_45_agents_still_strand_and_say_so():
    snap = spatial(
        n_agents=45, rng=0, workspace=20.0, beacon_range=30.0, drift="thesis"
    ).run_to_rest()
    assert not snap["at_rest"] and snap["not_at_rest"].startswith("out_of_range")
    assert snap["metrics"]["out_of_range"] > 0


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(12, 40),
    formation=st.sampled_from(["wedge", "line"]),
)
def test_an_anchored_formation_keeps_its_leader_on_the_meeting_points_track(seed, n, formation):
    model = spatial(n_agents=n, formation=formation, rng=seed, drift="anchored")
    snap = model.run_to_rest()
    assert snap["at_rest"] and invariants.violations(snap) == []
    assert model.spatial.drift() < 1e-9


def test_with_the_thesis_drift_each_wedge_balance_moves_the_leader_on():
    model = spatial(n_agents=30, rng=1, drift="thesis")
    snap = model.run_to_rest()
    assert snap["at_rest"] and snap["metrics"]["balance_maneuvers"] > 0
    assert model.spatial.drift() >= snap["metrics"]["balance_maneuvers"] - 1e-9


def test_a_lost_agent_walks_on_when_told_to_and_stays_by_default():
    for lost, moves in (("stay", False), ("walk", True)):
        model = spatial(n_agents=4, rng=1, beacon_range=0.5, lost=lost)
        start = {a: a.world_pos.copy() for a in model.spatial.searchers}
        model.run_for(5.0)
        moved = [not np.array_equal(a.world_pos, p) for a, p in start.items()]
        assert all(moved) if moves else not any(moved), lost
        if moves:  # at searching velocity, never faster
            for a, p in start.items():
                assert float(np.hypot(*(a.world_pos - p))) <= 5.0 + MOTION_DT + 1e-9


@settings(max_examples=30, deadline=None)
@given(
    points=st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=0, max_size=40),
    at=st.lists(st.tuples(st.floats(-25, 25), st.floats(-25, 25)), min_size=1, max_size=10),
    reach=st.floats(0.1, 15.0),
)
def test_the_tree_queries_answer_as_a_test_of_every_pair(points, at, reach):
    pts, here = np.array(points).reshape(-1, 2), np.array(at)
    index = tree(pts)
    found, dist = nearest_within(index, pts, here, reach)
    pairs = dict(contacts(index, pts, here, reach))
    for row, q in enumerate(here):
        all_d = np.hypot(*(pts - q).T) if len(pts) else np.array([])
        heard = all_d[all_d <= reach]
        want = float(heard.min()) if heard.size else math.inf
        assert dist[row] == want
        if heard.size:
            assert pairs[row] == int(np.argmin(all_d)) and found[row] >= 0
        else:
            assert row not in pairs and found[row] == -1
