"""The six switches of section 3.2.2: golden slots, a leader that stays put, and a formation
that keeps working (joins, balances, further switches) after every switch."""

from __future__ import annotations

import itertools

import pytest
from helpers import chain, run_valid, slots

from model import FormationModel

PAIRS = list(itertools.permutations(["wedge", "line", "column"], 2))


def column_order(places: dict[int, tuple[str, int]]) -> list[int]:
    """The zigzag order L1, R1, L2, R2, ... that the column takes (the rest when a side ends)."""
    left = sorted((i for i, p in places.items() if p[0] == "left"), key=lambda i: places[i][1])
    right = sorted((i for i, p in places.items() if p[0] == "right"), key=lambda i: places[i][1])
    order = []
    for k in range(max(len(left), len(right))):
        order += left[k : k + 1] + right[k : k + 1]
    return order


def expected_after(source: str, target: str, places: dict) -> dict[int, tuple[str, int]]:
    """Where each member of the source chain must sit after the switch."""
    followers = {i: p for i, p in places.items() if p[0] != "leader"}
    if target == "column":
        if source == "column":
            return followers
        return {i: ("right", k + 1) for k, i in enumerate(column_order(followers))}
    if source == "column":
        out = {}
        for ident, (_, k) in followers.items():
            out[ident] = ("left", (k + 1) // 2) if k % 2 else ("right", k // 2)
        return out
    return followers


@pytest.mark.parametrize("n", [7, 8])
@pytest.mark.parametrize(("source", "target"), PAIRS)
def test_switch_lands_every_member_on_its_slot(source, target, n):
    model = FormationModel(n_agents=n, formation=source, arrival="random", rng=n)
    before = run_valid(model)
    model.order_switch(target)
    after = run_valid(model)
    assert after["formation"] == target
    assert after["metrics"]["switches"] == 1
    places_before = chain(before)
    places_after = chain(after)
    for ident, place in expected_after(source, target, places_before).items():
        assert places_after[ident] == place, (ident, source, target)
    leader = next(i for i, p in places_before.items() if p[0] == "leader")
    assert places_after[leader][0] == "leader", "the leader keeps its role"
    pos_b = {a["id"]: a["pos"] for a in before["agents"]}
    pos_a = {a["id"]: a["pos"] for a in after["agents"]}
    assert pos_a[leader] == pytest.approx(pos_b[leader]), "the leader does not move"


# Per PROTOCOL-NOTES: what follower i does in each switch (units of d, frame x right, y forward).
def test_wedge_to_line_moves_follower_i_forward_i():
    model = FormationModel(n_agents=9, formation="wedge", arrival="alternate_ends", rng=0)
    before = run_valid(model)
    model.order_switch("line")
    after = run_valid(model)
    s_b, s_a = slots(before), slots(after)
    for ident, (_, i) in chain(before).items():
        assert (s_a[ident][0] - s_b[ident][0], s_a[ident][1] - s_b[ident][1]) == (0.0, float(i))


def test_line_to_column_interleaves_left_odd_right_even():
    model = FormationModel(n_agents=9, formation="line", arrival="alternate_ends", rng=0)
    before = run_valid(model)
    model.order_switch("column")
    after = run_valid(model)
    s_a = slots(after)
    for ident, (side, i) in chain(before).items():
        if side == "left":
            assert s_a[ident] == (0.0, -(2.0 * i - 1))
        elif side == "right":
            assert s_a[ident] == (0.0, -2.0 * i)


def test_column_to_wedge_sends_odd_members_left_and_even_right():
    model = FormationModel(n_agents=8, formation="column", arrival="right_end", rng=0)
    before = run_valid(model)
    model.order_switch("wedge")
    after = run_valid(model)
    s_a = slots(after)
    for ident, (_, k) in chain(before).items():
        if k == 0:
            continue
        i = (k + 1) // 2 if k % 2 else k // 2
        x = -float(i) if k % 2 else float(i)
        assert s_a[ident] == (x, -float(i))


@pytest.mark.parametrize(("first", "second"), [("line", "column"), ("column", "wedge")])
@pytest.mark.parametrize("source", ["wedge", "line", "column"])
def test_joins_balances_and_switches_keep_working_after_a_switch(source, first, second):
    if first == source:
        first, second = second, first
    arrivals = [{"t": 30.0 * k, "arrive": "random"} for k in range(1, 9)]
    later = [{"t": 400.0 + 30.0 * k, "arrive": "leader"} for k in range(6)]
    last = [{"t": 800.0 + 30.0 * k, "arrive": "left_end"} for k in range(5)]
    events = [
        *arrivals,
        {"t": 350.0, "switch": first},
        *later,
        {"t": 750.0, "switch": second},
        *last,
    ]
    model = FormationModel(events=events, formation=source, rng=1)
    snap = run_valid(model)
    assert snap["metrics"]["switches"] == 2
    assert snap["metrics"]["joins"] == 19
    assert snap["metrics"]["balance_maneuvers"] >= 1, "joins after a switch still balance"


# Found by adversarial fuzzing: a join wave that reaches the holding leader after one side has
# already answered Held used to be overtaken by the column zigzag on that side.
CROSSING_AFTER_HELD = [
    ("wedge", [{"t": 0.0, "arrive": "leader"}] * 2 + [{"t": 99.5, "arrive": "left_end"}], 6),
    ("line", [{"t": 0.0, "arrive": "leader"}] * 3 + [{"t": 99.0, "arrive": "right_end"}], 98),
    ("line", [{"t": 0.0, "arrive": "leader"}] * 3 + [{"t": 98.0, "arrive": "right_end"}], 187),
]


@pytest.mark.parametrize(("formation", "arrivals", "seed"), CROSSING_AFTER_HELD)
def test_a_join_wave_crossing_the_leader_after_a_side_is_held_is_drained_first(
    formation, arrivals, seed
):
    events = [*arrivals, {"t": 100.0, "switch": "column"}]
    model = FormationModel(
        formation=formation, events=events, latency_model="exponential", rng=seed
    )
    snap = run_valid(model)
    assert snap["formation"] == "column"


def test_an_order_that_would_make_a_later_scripted_switch_a_no_op_is_refused():
    model = FormationModel(
        formation="line", n_agents=3, arrival_interval=1.0, switches=["wedge@10", "line@20"], rng=0
    )
    model.run_until(5)
    with pytest.raises(ValueError, match="already 'wedge'"):
        model.order_switch("wedge")
    model.order_switch("column")
    assert run_valid(model)["formation"] == "line"
