"""Joining in the six cases of section 3.2, for line, wedge and column: golden geometry."""

from __future__ import annotations

import pytest
from helpers import chain, member_at, run_valid, slots

from model import FormationModel
from model.protocol.state import Formation
from model.world.geometry import ideal_slot

# Four arrivals at the leader, one at a time, build two members on each side in line and
# wedge (each pair of right joins forces a balance, which fills the left side); a fifth join
# anywhere then triggers no balance, so the join alone is seen.
BUILD = ["leader"] * 4


def build_then_join(formation: str, build: list, target) -> tuple[dict, dict, int]:
    """Snapshots before and after one more arrival at target, and the newcomer's id."""
    events = [{"t": 30.0 * i, "arrive": a} for i, a in enumerate(build)]
    before_model = FormationModel(events=events, formation=formation, rng=3)
    before = run_valid(before_model)
    events.append({"t": 30.0 * len(build), "arrive": target})
    model = FormationModel(events=events, formation=formation, rng=3)
    after = run_valid(model)
    newcomer = max(a["id"] for a in after["agents"])
    return before, after, newcomer


def expected_slots(snapshot: dict) -> dict[int, tuple[float, float]]:
    formation = Formation(snapshot["formation"])
    return {i: ideal_slot(formation, side, k) for i, (side, k) in chain(snapshot).items()}


CASES_LINE_WEDGE = [
    # (case of section 3.2, arrivals before, member met, where the newcomer must land)
    ("leader without neighbours", [], "leader", ("right", 1)),
    ("leader with a right follower", ["leader", "leader"], "leader", ("right", 1)),
    ("last right follower", BUILD, "right_end", ("right", 3)),
    ("right follower, not the last", BUILD, {"side": "right", "index": 1}, ("right", 2)),
    ("last left follower", BUILD, "left_end", ("left", 3)),
    ("left follower, not the last", BUILD, {"side": "left", "index": 1}, ("left", 2)),
]


@pytest.mark.parametrize("formation", ["line", "wedge"])
@pytest.mark.parametrize(("case", "build", "target", "lands"), CASES_LINE_WEDGE)
def test_join_in_line_and_wedge(formation, case, build, target, lands):
    before, after, newcomer = build_then_join(formation, build, target)
    assert not after["joins"][-1]["balanced"], "the scenario must isolate the join"
    places = chain(after)
    assert places[newcomer] == lands, case
    # every member sits exactly on its slot relative to the leader
    assert slots(after) == expected_slots(after)
    # the member met is the newcomer's inner neighbour; the ones beyond it moved one out
    side, k = lands
    met = member_at(after, side, k - 1)
    inner = "left" if side == "right" else "right"
    ids = {a["id"]: a for a in after["agents"]}
    assert ids[newcomer][inner] == met
    for ident, (s, i) in chain(before).items():
        if s == side and i >= k:
            assert places[ident] == (side, i + 1), "members beyond the newcomer shift outwards"


def test_wedge_join_moves_the_leader_side_forward_one_and_the_outer_side_outwards():
    before, after, _ = build_then_join("wedge", BUILD, {"side": "right", "index": 1})
    b = {a["id"]: a["pos"] for a in before["agents"]}
    a = {x["id"]: x["pos"] for x in after["agents"]}
    places = chain(before)
    for ident, (side, i) in places.items():
        dx, dy = a[ident][0] - b[ident][0], a[ident][1] - b[ident][1]
        if side == "right" and i >= 2:
            assert (dx, dy) == pytest.approx((1.0, 0.0)), "R2.. shift right"
        else:
            assert (dx, dy) == pytest.approx((0.0, 1.0)), "R1, the leader and the left go forward"


def test_line_join_moves_nobody_on_the_leader_side():
    before, after, _ = build_then_join("line", BUILD, {"side": "left", "index": 1})
    b = {a["id"]: a["pos"] for a in before["agents"]}
    a = {x["id"]: x["pos"] for x in after["agents"]}
    for ident, (side, i) in chain(before).items():
        moved = (a[ident][0] - b[ident][0], a[ident][1] - b[ident][1])
        expected = (-1.0, 0.0) if side == "left" and i >= 2 else (0.0, 0.0)
        assert moved == pytest.approx(expected)


CASES_COLUMN = [
    ("leader without neighbours", [], "leader", ("right", 1)),
    ("leader with a follower", ["leader"], "leader", ("right", 1)),
    ("last follower", ["leader", "right_end", "right_end"], "right_end", ("right", 4)),
    (
        "follower, not the last",
        ["leader", "right_end", "right_end"],
        {"side": "right", "index": 1},
        ("right", 2),
    ),
    ("a 'left end' is the leader", ["leader", "right_end"], "left_end", ("right", 1)),
]


@pytest.mark.parametrize(("case", "build", "target", "lands"), CASES_COLUMN)
def test_join_in_a_column_goes_behind_the_member_met(case, build, target, lands):
    _, after, newcomer = build_then_join("column", build, target)
    assert chain(after)[newcomer] == lands, case
    assert slots(after) == expected_slots(after)
    assert all(a["role"] != "left_follower" for a in after["agents"])


def test_joins_keep_the_heading_of_the_initial_leader():
    model = FormationModel(n_agents=9, formation="wedge", heading=(1.0, 1.0), rng=5)
    snap = run_valid(model)
    assert snap["heading"] == pytest.approx([2**-0.5, 2**-0.5])
