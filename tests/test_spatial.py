"""Spatial mode (section 4.1): scattered free agents find the moving formation by its beacons,
join where they meet it, and the run comes to rest valid; its inputs are checked up front."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import run_cli
from hypothesis import example, given, settings
from hypothesis import strategies as st

from analysis.report import write_report
from batch import load_sweep, read_table, run_sweep
from batch.sweep import SHIPPED, parse_sweep
from model import FormationModel, invariants
from model.modes.spatial import MOTION_DT

ROOT = Path(__file__).resolve().parents[1]
WEDGE_11 = ROOT / "scenarios" / "spatial-wedge-11.json"


def spatial(**kw) -> FormationModel:
    """A spatial model with the section 4.1 values unless told otherwise."""
    params = {
        "mode": "spatial",
        "n_agents": 11,
        "formation": "wedge",
        "formation_velocity": 0.1,
        "searching_velocity": 1.0,
        **kw,
    }
    return FormationModel(**params)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    fv=st.sampled_from([0.0, 0.05, 0.1, 0.3]),
    extra=st.sampled_from([0.2, 0.9, 2.0]),
    period=st.sampled_from([0.5, 1.0, 2.0]),
    formation=st.sampled_from(["wedge", "line", "column"]),
)
@example(seed=1, fv=0.3, extra=2.0, period=2.0, formation="line")  # one agent strays out of range
def test_the_11_agent_spatial_formation_comes_to_rest_valid(seed, fv, extra, period, formation):
    model = spatial(
        rng=seed,
        formation=formation,
        formation_velocity=fv,
        searching_velocity=fv + extra,
        beacon_period=period,
    )
    snap = model.run_to_rest()
    m = snap["metrics"]
    if m["out_of_range"]:  # section 4.2.2: an agent that hears no HELLO stays where it is
        assert not snap["at_rest"] and m["joins"] + m["out_of_range"] == 10
        assert all(not s.hearing for s in model.spatial.searchers.values())
        return
    assert invariants.violations(snap) == []
    assert m["joins"] == 10 and m["beacons"] > 0


def test_the_section_4_1_scenario_balances_at_least_once_in_every_seed():
    for seed in range(10):
        snap = FormationModel.from_scenario(WEDGE_11, rng=seed).run_to_rest()
        assert invariants.violations(snap) == [], seed
        assert snap["metrics"]["balance_maneuvers"] >= 1, seed
        assert snap["formation"] == "wedge" and len(snap["agents"]) == 11


def test_same_seed_same_snapshot_and_seeds_give_different_arrival_orders():
    a = spatial(rng=7).run_to_rest()
    b = spatial(rng=7).run_to_rest()
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    orders = {
        tuple((j["met_side"], j["met_index"]) for j in spatial(rng=s).run_to_rest()["joins"])
        for s in range(6)
    }
    assert len(orders) > 1


def test_each_join_records_the_member_met_and_the_arrival_order_emerges():
    met = []
    for seed in range(5):
        for join in spatial(rng=seed).run_to_rest()["joins"]:
            side, index = join["met_side"], join["met_index"]
            assert (side, index) == ("unknown", -1) or (index == 0) == (side == "leader")
            met.append(side)
    # not one scripted policy: agents meet the leader and followers on both sides
    assert {"leader", "left", "right"} <= set(met)


def test_scripted_joins_record_the_member_met_too():
    model = FormationModel(
        events=[{"t": 0, "arrive": "leader"}, {"t": 20, "arrive": {"side": "right", "index": 1}}],
        rng=0,
    )
    joins = model.run_to_rest()["joins"]
    assert [(j["met_side"], j["met_index"]) for j in joins] == [("leader", 0), ("right", 1)]


def test_free_agents_move_at_searching_velocity_and_stop_when_met():
    model = spatial(rng=3, searching_velocity=0.8)
    free = [a for a in model.agents if a is not model.leader_agent]
    before = {a: a.world_pos.copy() for a in free}
    moved = 0
    while model.running and model.time < 200:
        model.step()
        for a in free:
            step = float(np.hypot(*(a.world_pos - before[a])))
            if a.offset is None:  # still free: never faster than sv
                assert step <= 0.8 * 1.0 + 1e-9
                moved += step > 0
            before[a] = a.world_pos.copy()
    assert moved > 0 and invariants.violations(model.snapshot()) == []


def test_an_agent_that_hears_no_beacon_does_not_move():
    # section 4.2.2: "When HELLO messages are not received, the free robot does not move."
    model = spatial(rng=1, n_agents=4, beacon_range=0.5, formation_velocity=0.0)
    start = {a.unique_id: a.world_pos.copy() for a in model.agents}
    snap = model.run_to_rest(max_time=30.0)
    assert not snap["at_rest"] and snap["metrics"]["joins"] == 0
    for a in model.agents:
        assert np.array_equal(a.world_pos, start[a.unique_id])


def test_two_free_agents_treat_each_other_as_obstacles():
    model = spatial(rng=0, n_agents=3, beacon_period=1000.0, formation_velocity=0.0)
    a, b = (x for x in model.agents if x is not model.leader_agent)
    a.world_pos, b.world_pos = np.array([-3.0, 10.0]), np.array([3.0, 10.0])
    model.spatial.searchers[a].course, model.spatial.searchers[b].course = 0.0, math.pi
    closest = math.inf
    for _ in range(40):
        model.run_for(MOTION_DT)
        closest = min(closest, float(np.hypot(*(a.world_pos - b.world_pos))))
    assert 0.5 * model.spatial.p.contact_range < closest
    assert closest >= model.spatial.p.contact_range - 1e-9
    assert a.world_pos[0] > -3.0 and b.world_pos[0] < 3.0  # they did approach


def test_beacons_are_counted_apart_from_the_protocol_messages():
    snap = spatial(rng=2).run_to_rest()
    m = snap["metrics"]
    assert m["beacons"] > 0
    assert "HELLO" not in json.dumps(m["messages_by_signal"])
    assert m["messages_total"] == sum(m["messages_by_signal"].values())
    scripted = FormationModel(n_agents=5, rng=0).run_to_rest()["metrics"]
    assert scripted["avoidance_episodes"] == 0 and scripted["lost_to_timeout"] == 0


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"mode": "flying"}, "mode 'flying'"),
        ({"mode": "spatial", "arrival": "leader"}, "arrival given with mode 'spatial'"),
        ({"mode": "spatial", "sequential": True}, "sequential=True with mode 'spatial'"),
        (
            {"mode": "spatial", "events": [{"t": 0, "arrive": "leader"}]},
            "events given with mode 'spatial'",
        ),
        (
            {"mode": "spatial", "formation_velocity": 1.0, "searching_velocity": 1.0},
            "searching_velocity 1.0",
        ),
        ({"searching_velocity": 0}, "searching_velocity 0"),
        ({"beacon_period": -1}, "beacon_period -1"),
        ({"beacon_range": 0}, "beacon_range 0"),
        ({"workspace": "big"}, "workspace 'big'"),
        ({"contact_range": float("nan")}, "contact_range nan"),
        ({"recovery_timeout": 0}, "recovery_timeout 0"),
        ({"obstacles": [{"square": [0, 0, 1]}]}, "obstacles[0]"),
    ],
)
def test_bad_spatial_input_is_one_line_naming_the_value(kwargs, named):
    with pytest.raises(ValueError) as info:
        FormationModel(**kwargs)
    assert named in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("scenario", "named"),
    [
        ({"mode": "spatial", "events": []}, "'events' with mode 'spatial'"),
        ({"n_agents": 4, "events": []}, "'n_agents' needs mode 'spatial'"),
    ],
)
def test_bad_spatial_scenarios_are_refused(scenario, named):
    with pytest.raises(ValueError, match=named):
        FormationModel.from_scenario(scenario)


def test_the_spatial_scenario_runs_from_the_command_line():
    proc = run_cli("run", "--scenario", WEDGE_11, "--seed", "4")
    assert proc.returncode == 0, proc.stderr
    assert "wedge of 11 agents" in proc.stdout and "invariants  all hold" in proc.stdout
    assert "beacons" in proc.stdout
    bad = run_cli("run", "--scenario", WEDGE_11, "--agents", "5")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_the_spatial_sweep_is_shipped_and_runs_with_its_columns(tmp_path):
    shipped = load_sweep(SHIPPED / "spatial.toml")
    assert len(shipped) == 4 * 3 * 2 * 5 + 3 * 2 * 2 + 3 * 2 * 1  # n, shapes, obstacles, seeds
    text = (SHIPPED / "spatial.toml").read_text()
    text = text.replace("n_agents = [11, 45, 100, 200, 500, 1000]", "n_agents = 11")
    text = text.replace('formation = ["wedge", "line", "column"]', 'formation = "wedge"')
    text = text[: text.index("[seeds_by.n_agents]")]
    sweep = parse_sweep(text.replace("seeds = 5", "seeds = 3"), "spatial-small")
    outcome = run_sweep(sweep, str(tmp_path / "out"), workers=1, progress=False)
    assert outcome.failed == 0
    runs = read_table(tmp_path / "out", "runs")
    assert len(runs) == 6 and (runs["violations"] == "").all()
    for column in ("avoidance_episodes", "recovery_error_max", "lost_to_timeout", "beacons"):
        assert column in runs.columns
    assert (runs["beacons"] > 0).all() and runs["arrival"].isna().all()
    with_obstacle = runs[runs["obstacles"] != "[]"]
    assert (with_obstacle["avoidance_episodes"] > 0).all()
    joins = read_table(tmp_path / "out", "joins")
    assert {"met_side", "met_index"} <= set(joins.columns)
    assert (runs["leader_drift"] >= 0).all()  # (issue 25: the leader's distance from its track)
    report = write_report(tmp_path / "out", tmp_path / "report").read_text()
    assert "# The spatial scenario at scale" in report and "largest side difference" in report
    for stem in ("spatial_rest", "spatial_paths"):
        assert (tmp_path / "report" / f"{stem}.png").stat().st_size > 0


def test_the_runs_table_keeps_the_drift_rule_given_beside_the_drift_measured(tmp_path):
    """The measured drift was stored as `drift` and overwrote the keyword's value."""
    sweep = parse_sweep(
        'seeds = 1\n[parameters]\nmode = "spatial"\nn_agents = 12\n'
        'drift = ["thesis", "anchored"]\n',
        "drift-rules",
    )
    assert run_sweep(sweep, str(tmp_path / "out"), workers=1, progress=False).failed == 0
    runs = read_table(tmp_path / "out", "runs")
    assert sorted(runs["drift"]) == ["anchored", "thesis"]
    assert (runs["leader_drift"] >= 0).all()
