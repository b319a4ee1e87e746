"""Obstacles (section 3.4): the recovery vector on hand-computed paths, the leg log, the
obstacle geometry, members that detour and recover their slots, and members lost to the
timeout that rejoin as free agents; every such run ends at rest and valid."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from model import FormationModel, invariants
from model.modes.spatial import Detour, recovery_vector
from model.protocol.state import Status
from model.world.obstacles import clearance, parse_obstacles, segment_clear

ROOT = Path(__file__).resolve().parents[1]
OBSTACLE = ROOT / "scenarios" / "obstacle.json"


# --- the recovery vector, by hand ------------------------------------------------------
def test_recovery_vector_on_a_hand_computed_detour_needs_atan2():
    # north at fv = 1 for ti = 4: ov = (0, 4); legs east 1 then north 3: tv = (1, 3)
    mv_x, mv_y, length, theta = recovery_vector(
        1.0, math.pi / 2, 4.0, [(0.0, 1.0, 1.0), (math.pi / 2, 1.0, 3.0)]
    )
    assert (mv_x, mv_y) == pytest.approx((-1.0, 1.0))
    assert length == pytest.approx(math.sqrt(2.0))
    assert theta == pytest.approx(3 * math.pi / 4)  # arctan(mv_y / mv_x) would say -45 degrees


def test_recovery_vector_with_speeds_and_a_protocol_shift():
    # west 2 for 1, north 2 for 2: tv = (-2, 4); ov = (0, 3) + shift (1, 0) = (1, 3)
    mv_x, mv_y, length, theta = recovery_vector(
        1.0, math.pi / 2, 3.0, [(math.pi, 2.0, 1.0), (math.pi / 2, 2.0, 2.0)], shift=(1.0, 0.0)
    )
    assert (mv_x, mv_y) == pytest.approx((3.0, -1.0))
    assert length == pytest.approx(math.sqrt(10.0))
    assert theta == pytest.approx(math.atan2(-1.0, 3.0))


@settings(max_examples=60, deadline=None)
@given(
    fv=st.floats(0.01, 5.0),
    alpha=st.floats(-math.pi, math.pi),
    ti=st.floats(0.0, 100.0),
    splits=st.lists(st.floats(0.01, 1.0), min_size=1, max_size=6),
)
def test_a_path_that_kept_the_formation_course_needs_no_recovery(fv, alpha, ti, splits):
    total = sum(splits)
    legs = [(alpha, fv, ti * s / total) for s in splits]
    _, _, length, _ = recovery_vector(fv, alpha, ti, legs)
    assert length == pytest.approx(0.0, abs=1e-6 * (1 + fv * ti))


@settings(max_examples=60, deadline=None)
@given(
    legs=st.lists(
        st.tuples(st.floats(-math.pi, math.pi), st.floats(0.0, 3.0), st.floats(0.0, 10.0)),
        max_size=8,
    ),
    ti=st.floats(0.0, 50.0),
)
def test_moving_by_mv_from_the_end_of_the_legs_lands_where_the_slot_went(legs, ti):
    _, _, length, theta = recovery_vector(0.5, 0.3, ti, legs)
    end = np.sum([[v * c * math.cos(b), v * c * math.sin(b)] for b, v, c in legs], axis=0)
    landed = end + length * np.array([math.cos(theta), math.sin(theta)])
    target = 0.5 * ti * np.array([math.cos(0.3), math.sin(0.3)])
    assert landed == pytest.approx(target, abs=1e-6 * (1 + ti + float(np.abs(end).sum())))


def test_the_log_opens_a_leg_only_past_5_degrees_or_at_a_new_speed():
    d = Detour(start=0.0, alpha=0.0, fv=0.1, offset0=(0.0, 0.0), pos=np.zeros(2))
    d.log(0.0, 0.0, 1.0)
    d.log(1.0, math.radians(4.0), 1.0)  # within 5 degrees: the same leg
    d.log(2.0, math.radians(10.0), 1.0)  # past 5 degrees of the leg's beta: a new leg
    d.log(3.0, math.radians(10.0), 0.5)  # a new speed: a new leg
    flat = [x for leg in d.logged(4.0) for x in leg]
    ten = math.radians(10.0)
    assert flat == pytest.approx([0.0, 1.0, 2.0, ten, 1.0, 1.0, ten, 0.5, 1.0])


# --- geometry and input ----------------------------------------------------------------
def test_signed_distances_of_circles_and_rectangles():
    circle, rect = parse_obstacles([{"circle": [0, 0, 1]}, {"rect": [2, -1, 4, 1]}])
    assert circle.distance(np.array([3.0, 4.0])) == pytest.approx(4.0)
    assert circle.distance(np.array([0.0, 0.5])) == pytest.approx(-0.5)
    assert rect.distance(np.array([3.0, 3.0])) == pytest.approx(2.0)
    assert rect.distance(np.array([5.0, 2.0])) == pytest.approx(math.sqrt(2.0))
    assert rect.distance(np.array([3.0, 0.0])) == pytest.approx(-1.0)
    assert rect.normal(np.array([3.0, 5.0])) == pytest.approx([0.0, 1.0])
    both = (circle, rect)
    assert clearance(both, np.array([1.5, 0.0])) == pytest.approx(0.5)
    assert not segment_clear(both, np.array([-5.0, 0.0]), np.array([5.0, 0.0]), 0.1)
    assert segment_clear(both, np.array([-5.0, 3.0]), np.array([5.0, 3.0]), 0.1)


@pytest.mark.parametrize(
    ("value", "named"),
    [
        ("circle", "obstacles 'circle'"),
        ([{"circle": [0, 0]}], "obstacles[0].circle [0, 0]: expected 3 finite numbers"),
        ([{"circle": [0, 0, -1]}], "radius -1"),
        ([{"rect": [1, 0, 0, 1]}], "expected x0 < x1 and y0 < y1"),
        ([{"circle": [0, 0, 1], "rect": [0, 0, 1, 1]}], "obstacles[0]"),
        ([{"rect": [0, 0, 1, True]}], "expected 4 finite numbers"),
    ],
)
def test_bad_obstacles_are_one_line_naming_the_value(value, named):
    with pytest.raises(ValueError) as info:
        FormationModel(obstacles=value)
    assert named in str(info.value) and "\n" not in str(info.value)


# --- runs with obstacles -----------------------------------------------------------------
def _run_sampling(model: FormationModel) -> tuple[dict, float]:
    """Run to rest; the least clearance any in-formation, not newly placed agent kept."""
    least = math.inf
    obstacles = model.spatial.p.obstacles
    while model.running and model.time < model.default_max_time():
        model.step()
        model.sync_positions()
        for a in model.agents:
            if a.SF is Status.FREE or a.detour is not None:
                least = min(least, clearance(obstacles, a.world_pos))
    return model.snapshot(), least


def test_members_behind_an_obstacle_recover_their_slots():
    for seed in range(3):
        model = FormationModel.from_scenario(OBSTACLE, rng=seed)
        snap, least = _run_sampling(model)
        m = snap["metrics"]
        assert invariants.violations(snap) == [], seed
        assert m["avoidance_episodes"] >= 1 and m["lost_to_timeout"] == 0
        episodes = model.spatial.episodes
        assert all(e["recovered"] for e in episodes)
        assert any(e["legs"] > 1 for e in episodes)  # they did turn away from the course
        assert m["recovery_error_max"] < 0.5
        assert least >= 0.0  # no detouring or free agent ever inside an obstacle


def test_a_member_blocked_past_the_timeout_rejoins_as_a_free_agent():
    model = FormationModel.from_scenario(OBSTACLE, rng=0, recovery_timeout=10.0)
    snap, _ = _run_sampling(model)
    m = snap["metrics"]
    assert invariants.violations(snap) == []
    assert m["lost_to_timeout"] >= 1 and m["leaves"] == m["lost_to_timeout"]
    assert m["heals_valid"] == m["leaves"]  # every leave healed to a valid formation
    assert m["rejoin_time"] is not None and m["rejoin_time"] > 0
    assert m["joins"] - m["leaves"] == len(snap["agents"]) - 1
    lost = [e for e in model.spatial.episodes if not e["recovered"]]
    assert len(lost) == m["lost_to_timeout"]
    assert all(e["end"] - e["start"] > 10.0 for e in lost)


def test_the_initial_leader_lost_to_the_timeout_hands_the_lead_on():
    # a circle right on the meeting point's path: the leader's own slot runs into it
    model = FormationModel(
        mode="spatial",
        n_agents=5,
        formation_velocity=0.1,
        obstacles=[{"circle": [0.0, 4.0, 1.0]}],
        recovery_timeout=5.0,
        rng=2,
    )
    first = model.leader_agent
    snap = model.run_to_rest()
    assert invariants.violations(snap) == []
    assert first.unique_id in {e["agent"] for e in model.spatial.episodes if not e["recovered"]}
    assert first.SF is Status.IN_FORMATION  # it found the formation again


def test_a_member_that_fails_on_its_detour_stops_there_and_the_formation_heals():
    """Found by review: the detour went on after the failure and its timeout left twice."""
    model = FormationModel(
        mode="spatial",
        n_agents=7,
        formation_velocity=0.0,
        obstacles=[{"circle": [0.5, 8.0, 1.5]}],
        recovery_timeout=8.0,
        failures=1,
        latency=0.5,
        rng=117,
    )
    snap = model.run_to_rest()
    m = snap["metrics"]
    assert model.at_rest() and invariants.violations(snap) == []
    assert m["failures"] == 1 and m["heals_valid"] == m["failures"] + m["leaves"]
    dead = next(h["agent"] for h in model.failures.heals if h["kind"] == "fail")
    ended = [e for e in model.spatial.episodes if e["agent"] == dead]
    assert ended and not ended[-1]["recovered"]  # its detour ended where it failed
    assert dead not in {a.unique_id for a in model.spatial.detouring}


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    x=st.floats(-4.0, 4.0),
    y=st.floats(6.0, 14.0),
    r=st.floats(0.5, 2.5),
    rect=st.booleans(),
    timeout=st.sampled_from([8.0, 60.0]),
)
def test_runs_through_an_obstacle_end_at_rest_and_valid(seed, x, y, r, rect, timeout):
    shape = {"rect": [x - r, y - r / 2, x + r, y + r / 2]} if rect else {"circle": [x, y, r]}
    model = FormationModel(
        mode="spatial",
        n_agents=7,
        formation_velocity=0.1,
        obstacles=[shape],
        recovery_timeout=timeout,
        rng=seed,
    )
    snap = model.run_to_rest()
    assert invariants.violations(snap) == []
    m = snap["metrics"]
    assert m["joins"] - m["leaves"] == 6


def test_obstacles_are_in_the_snapshot_and_drawn(tmp_path):
    from PIL import Image

    from model.io.draw import OBSTACLE_COLOUR, draw_panels

    snap = FormationModel.from_scenario(OBSTACLE, rng=1).run_to_rest()
    assert snap["obstacles"] == [{"circle": [0.5, 14.0, 1.5]}, {"rect": [-6.0, 22.0, -2.5, 24.0]}]
    draw_panels([("obstacles", snap)], tmp_path / "o.png")
    want = tuple(int(OBSTACLE_COLOUR[i : i + 2], 16) for i in (1, 3, 5))
    with Image.open(tmp_path / "o.png") as image:
        colours = image.convert("RGB").getcolors(maxcolors=1 << 20)
    assert sum(n for n, c in colours if c == want) > 500


@pytest.mark.parametrize("who", ["leader", "inner_right", "end_left"])
def test_a_graceful_leave_closes_the_shape_around_the_gap(who):
    model = FormationModel(n_agents=8, arrival="alternate_ends", sequential=True, rng=0)
    model.run_to_rest()
    leader = model.leader_agent
    agent = {
        "leader": leader,
        "inner_right": leader.right_n,
        "end_left": model.resolve(model_selector("left_end")),
    }[who]
    model.member_departs(agent)
    while model.running:  # a balance may follow; the departed agent stays free
        model.step()
    snap = model.snapshot()
    assert agent.SF is Status.FREE and agent not in model.members
    assert snap["metrics"]["leaves"] == 1 and snap["heals"][0]["valid"]
    assert agent.unique_id not in {a["id"] for a in snap["agents"]}  # gone, not a member
    assert invariants.violations(snap) == []
    assert len(model.members) == 7


def model_selector(name: str):
    """A member selector by name."""
    from model.modes.script import parse_selector

    return parse_selector(name, "test")


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.one_of(
            st.tuples(st.just("circle"), st.floats(-30, 30), st.floats(-30, 30), st.floats(0.1, 8)),
            st.tuples(
                st.just("rect"), st.floats(-30, 30), st.floats(-30, 30),
                st.floats(0.1, 10), st.floats(0.1, 10),
            ),
        ),
        min_size=1, max_size=3,
    ),
    st.lists(st.tuples(st.floats(-40, 40), st.floats(-40, 40)), max_size=20),
    st.lists(
        st.tuples(st.integers(0, 2), st.floats(0, 2 * math.pi), st.floats(-0.2, 0.8)),
        max_size=20,
    ),
    st.sampled_from([0.0, 0.05, 0.1, 0.5, 2.0]),
)  # fmt: skip
def test_the_coarse_obstacle_test_leaves_out_no_rider_the_exact_test_would_stop(
    shapes, anywhere, near, fv
):
    """The riders' vectorised pre-test (Spatial._near_obstacles) may keep too many, never too
    few: every rider whose slot comes within the margin, now or one tick on, is kept (riders
    anywhere, and riders just off an obstacle's bounding circle, where the tick's motion and
    the margin decide)."""
    from model.modes.spatial import MOTION_DT

    obstacles = [
        {"circle": [x, y, size[0]]}
        if kind == "circle"
        else {"rect": [x, y, x + size[0], y + size[1]]}
        for kind, x, y, *size in shapes
    ]
    parsed = parse_obstacles(obstacles)
    assume(clearance(parsed, np.zeros(2)) > 0.5)  # (clear of the leader at the meeting point)
    offsets = list(anywhere)
    for k, angle, gap in near:  # (heading (0, 1) and spacing 1: an offset is a world point)
        cx, cy, r = parsed[k % len(parsed)].bounding_circle()
        offsets.append((cx + (r + gap) * math.cos(angle), cy + (r + gap) * math.sin(angle)))
    assume(offsets)
    model = FormationModel(
        n_agents=len(offsets) + 1, mode="spatial", formation="wedge", rng=0,
        formation_velocity=fv, searching_velocity=fv + 1.0, obstacles=obstacles,
    )  # fmt: skip
    spatial = model.spatial
    assert (model.spacing, model.heading) == (1.0, (0.0, 1.0))
    riders = list(model.agents)[: len(offsets)]
    for agent, offset in zip(riders, offsets, strict=True):
        agent.offset = list(offset)
    kept = set(map(id, spatial._near_obstacles(riders)))
    for agent in riders:
        here = spatial._slot_world(agent)
        nxt = spatial._slot_world(agent, MOTION_DT)
        exact = min(clearance(spatial.p.obstacles, nxt), clearance(spatial.p.obstacles, here))
        if exact < spatial.margin:
            assert id(agent) in kept, (agent.offset, exact)
