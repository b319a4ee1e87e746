"""The thesis's figures are drawn from runs, written as readable pictures, and each panel shows
what its caption says: the shape, the side counts, and whether it is at rest."""

from __future__ import annotations

import re

import pytest
from PIL import Image

from analysis.figures import (
    figure_4_1_panels,
    side_counts,
    switch_panels,
    switches_panels,
    write_figures,
)
from model.world import invariants
from model.world.shape import chain_positions, slot_errors

EXACT = 1e-9


def in_slots(snapshot) -> bool:
    """Every member on the leader's chain sits exactly on its slot of the snapshot's shape."""
    errors = slot_errors(snapshot)
    return bool(errors) and all(e is not None and e < EXACT for e in errors.values())


def claimed_sides(caption: str) -> tuple[int, int]:
    found = re.search(r"(\d+) left, (\d+) right", caption)
    assert found, caption
    return int(found[1]), int(found[2])


def test_every_figure_is_written(tmp_path):
    paths = write_figures(tmp_path, frames_every=25.0)
    names = {p.name for p in paths}
    assert names == {
        "figure_4_1.png",
        "figure_4_2.png",
        "figure_4_3.png",
        "switches.png",
        "run.gif",
    }
    for path in paths:
        with Image.open(path) as image:
            assert image.width >= 600 and image.height >= 300
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames > 5, "the animation shows the run, not one frame"


@pytest.fixture(scope="module")
def panels():
    return figure_4_1_panels()


def test_figure_4_1_a_shows_agents_scattered_around_the_meeting_point(panels):
    a = panels[0]
    assert a.caption.startswith("a) agents scattered around the meeting point")
    roles = [agent["role"] for agent in a.snapshot["agents"]]
    assert len(roles) == 11 and roles.count("leader") == 1 and roles.count("free") == 10
    spots = {tuple(agent["pos"]) for agent in a.snapshot["agents"]}
    assert len(spots) == 11
    assert not a.quiet and not a.at_rest


def test_figure_4_1_b_is_a_wedge_one_side_two_longer_every_member_in_its_slot(panels):
    b = panels[1]
    assert b.caption.startswith("b) one side two longer")
    snap = b.snapshot
    left, right = side_counts(snap)
    assert abs(left - right) == 2
    assert (left, right) == claimed_sides(b.caption) == b.sides
    assert snap["formation"] == "wedge" and b.shape == "wedge"
    assert in_slots(snap), "every member sits on its wedge slot (no follower level with the leader)"
    assert len(chain_positions(snap)) == left + right + 1
    assert "slots held when the leader counts the join" in b.caption
    assert not b.quiet and not b.at_rest  # the balance maneuver is due


def test_figure_4_1_b_says_why_no_instant_shows_that_state(panels):
    # The caption's reason: at the count the leader hands its role on in the same step, so the
    # step before has members off their slots and the count itself has no leader at all.
    from analysis.figures import SEED
    from model import FormationModel

    model = FormationModel(n_agents=11, formation="wedge", arrival="random", rng=SEED)
    count_time = float(re.search(r"t = (\d+)", panels[1].caption)[1])
    model.run_until(count_time - 1)
    before = model.snapshot()
    assert not in_slots(before)
    assert model.balance_maneuvers == panels[2].snapshot["metrics"]["balance_maneuvers"] - 1
    model.run_until(count_time)
    assert [a for a in model.snapshot()["agents"] if a["role"] == "leader"] == []


def test_figure_4_1_c_and_d_are_balanced_wedges(panels):
    c, d = panels[2], panels[3]
    assert c.caption.startswith("c) after the balance maneuver")
    assert d.caption.startswith("d) the final wedge")
    for panel in (c, d):
        left, right = side_counts(panel.snapshot)
        assert abs(left - right) <= 1 and (left, right) == claimed_sides(panel.caption)
        assert panel.snapshot["formation"] == "wedge" and in_slots(panel.snapshot)
        assert panel.quiet
    assert c.snapshot["metrics"]["balance_maneuvers"] >= 1
    assert not c.at_rest  # more agents are still to come
    assert d.at_rest and invariants.violations(d.snapshot) == []
    assert len(chain_positions(d.snapshot)) == 11


@pytest.mark.parametrize(("source", "target"), [("wedge", "line"), ("line", "wedge")])
def test_figures_4_2_and_4_3_show_the_switch_under_way_then_the_new_shape(source, target):
    during, after = switch_panels(source, target)
    assert during.caption == f"a) switching from {source} to {target}"
    assert not during.quiet and not during.at_rest and not in_slots(during.snapshot)
    assert after.caption == f"b) agents in a {target}"
    assert after.snapshot["formation"] == target and in_slots(after.snapshot)
    assert after.at_rest and invariants.violations(after.snapshot) == []


def test_each_switch_panel_ends_in_its_target_shape_at_rest():
    pairs = []
    for panel, before, cost in switches_panels():
        source, target = re.match(r"(\w+) → (\w+) \((\d+) messages\)", panel.caption).groups()[:2]
        pairs.append((source, target))
        assert before["formation"] == source and panel.snapshot["formation"] == target
        assert panel.at_rest and in_slots(panel.snapshot)
        assert invariants.violations(panel.snapshot) == []
        assert f"({cost} messages)" in panel.caption
    assert len(set(pairs)) == 6
