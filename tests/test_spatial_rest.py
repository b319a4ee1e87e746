"""Spatial runs come to rest, or end in a reported outcome, on any valid input (issue 13.1).

A heal closes on the protocol's own state, never on the searchers' motion clock; a detour past
its timeout that cannot leave yet still recovers; a run that cannot come to rest says why in
its snapshot (``not_at_rest``) instead of running into a horizon for no stated reason.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from model import FormationModel, invariants

# The reported case: a 2-member column whose leader times out behind an obstacle.
REPORTED = {
    "mode": "spatial",
    "n_agents": 2,
    "formation": "column",
    "formation_velocity": 0.1,
    "obstacles": [{"circle": [0, 20, 0.5]}],
    "recovery_timeout": 5.0,
}
#: What a spatial run may end in besides rest (docs/protocol.md section 10).
OUTCOMES = ("out_of_range", "blocked_slot")


def _rests_valid(snap: dict) -> None:
    assert snap["at_rest"], f"not at rest at t={snap['time']}: {snap.get('not_at_rest')}"
    assert invariants.violations(snap) == []
    assert all(h["heal_time"] is not None and h["valid"] for h in snap["heals"])
    m = snap["metrics"]
    assert m["heals_valid"] == m["leaves"] + m["failures"]


@pytest.mark.parametrize(
    "extra",
    [
        {"latency": 0.3},
        {"latency": 0.3, "latency_model": "uniform"},
        {"latency": 0.3, "latency_model": "exponential"},
        {"latency": 1.0, "timed_moves": True},
    ],
    ids=["latency-0.3", "uniform", "exponential", "timed-moves"],
)
def test_a_heal_after_a_timeout_leave_closes_while_the_leaver_searches(extra):
    for seed in (0, 1):
        model = FormationModel(**REPORTED, **extra, rng=seed)
        snap = model.run_to_rest()
        _rests_valid(snap)
        assert snap["metrics"]["lost_to_timeout"] >= 1


def test_a_lone_member_past_its_timeout_still_recovers_its_slot():
    # it cannot leave (no other member would remain), so it must go on testing for recovery
    model = FormationModel(
        mode="spatial",
        n_agents=1,
        formation_velocity=0.1,
        obstacles=[{"circle": [0, 5, 1.5]}],
        recovery_timeout=5.0,
        rng=0,
    )
    snap = model.run_to_rest()
    _rests_valid(snap)
    (episode,) = model.spatial.episodes
    assert episode["recovered"] and episode["end"] - episode["start"] > 5.0


def test_rest_is_judged_on_where_the_members_are_now_not_where_they_were_last_drawn():
    # found by the random batch: a member's stored world position, from its detour's end,
    # was ahead of its slot, so the last obstacle looked passed a tick early; the motion tick
    # that followed at the same instant saw it ahead again and the run stopped, not at rest
    model = FormationModel(
        mode="spatial",
        n_agents=1,
        formation="column",
        formation_velocity=0.05,
        timed_moves=True,
        obstacles=[
            {"rect": [-3.763357022550799, 23.264594814235004, 0.08642704418013603, 25.97985726612]},
            {"rect": [1.532970915160738, 21.496117705388784, 3.584046557285304, 23.03468674116]},
        ],
        recovery_timeout=10.0,
        latency=0.212,
        latency_model="exponential",
        searching_velocity=0.35,
        beacon_period=0.5,
        rng=1281,
    )
    _rests_valid(model.run_to_rest())


def test_an_obstacle_on_the_meeting_point_is_refused_in_one_line():
    with pytest.raises(ValueError) as info:
        FormationModel(mode="spatial", n_agents=3, obstacles=[{"circle": [0.5, 0.0, 0.6]}])
    text = str(info.value)
    assert "\n" not in text and "obstacles[0]" in text and "meeting point" in text


def test_searchers_out_of_range_of_a_standing_formation_end_the_run_and_say_so():
    model = FormationModel(
        mode="spatial", n_agents=4, beacon_range=0.5, formation_velocity=0.0, rng=1
    )
    snap = model.run_to_rest()
    assert not snap["at_rest"] and not model.running
    assert snap["not_at_rest"].startswith("out_of_range: agents [2, 3, 4]")
    assert snap["time"] < 5.0  # over at the first beacon round, not at a distant horizon
    assert snap["metrics"]["out_of_range"] == 3
    assert invariants.violations(snap)[0].startswith("not at rest: out_of_range")


def test_a_slot_inside_an_obstacle_of_a_standing_formation_is_reported():
    # a column standing still with its third and fourth slots inside a circle
    model = FormationModel(
        mode="spatial",
        n_agents=6,
        formation="column",
        formation_velocity=0.0,
        obstacles=[{"circle": [1.0, -5.7, 2.3]}],
        recovery_timeout=10.0,
        latency=5.0,
        latency_model="uniform",
        searching_velocity=0.3,
        beacon_period=2.0,
        rng=342,
    )
    snap = model.run_to_rest(max_time=600.0)
    assert not snap["at_rest"] and snap["metrics"]["lost_to_timeout"] >= 1
    assert snap["not_at_rest"].startswith("blocked_slot: agents [")


@st.composite
def spatial_runs(draw: st.DrawFn) -> dict:
    """Small spatial runs over latency models, latencies, timed moves, speeds and obstacles."""
    fv = draw(st.sampled_from([0.0, 0.05, 0.1, 0.2, 0.4]))
    obstacles = []
    for _ in range(draw(st.integers(0, 2))):
        x, y = draw(st.floats(-6, 6)), draw(st.floats(-8, 25))
        if draw(st.booleans()):
            obstacles.append({"circle": [x, y, draw(st.floats(0.2, 3.0))]})
        else:
            w, h = draw(st.floats(0.3, 4.0)), draw(st.floats(0.3, 4.0))
            obstacles.append({"rect": [x, y, x + w, y + h]})
    return {
        "mode": "spatial",
        "n_agents": draw(st.integers(1, 5)),
        "formation": draw(st.sampled_from(["wedge", "line", "column"])),
        "formation_velocity": fv,
        "timed_moves": fv > 0 and draw(st.booleans()),
        "latency_model": draw(st.sampled_from(["constant", "uniform", "exponential"])),
        "latency": draw(st.floats(0.05, 5.0)),
        "searching_velocity": fv + draw(st.sampled_from([0.3, 1.0, 2.0])),
        "beacon_period": draw(st.sampled_from([0.5, 1.0, 2.0])),
        "obstacles": obstacles,
        "recovery_timeout": draw(st.sampled_from([2.0, 5.0, 10.0, 60.0])),
        "rng": draw(st.integers(0, 2**32 - 1)),
    }


@settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(spatial_runs())
@example({**REPORTED, "latency": 0.3, "rng": 0})
def test_every_spatial_run_comes_to_rest_or_ends_in_a_reported_outcome(params):
    try:
        model = FormationModel(**params)
    except ValueError as exc:  # an obstacle on the meeting point: bad input, said in one line
        assert "meeting point" in str(exc)
        assume(False)
    snap = model.run_to_rest(max_time=3000.0)  # (rest came by t = 725 in 486 of 500 runs)
    if snap["at_rest"]:
        _rests_valid(snap)
        return
    why = snap["not_at_rest"]
    assert why.split(":")[0] in OUTCOMES, why
    m = snap["metrics"]
    if why.startswith("out_of_range"):
        assert m["out_of_range"] >= 1 and not model.running  # ended early, for good
    else:
        assert params["formation_velocity"] == 0 and params["obstacles"]
        assert m["avoidance_episodes"] >= 1
