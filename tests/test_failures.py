"""Failures, graceful leaves and heals: the gap closes, a new leader is found, the shape is
restored and rebalanced, at the message cost and heal time docs/protocol.md section 11 gives."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import FAULT_LOSSES, scripts

from batch.execute import METRIC_COLUMNS, run_one
from batch.sweep import LATER_KEYWORDS, load_sweep, run_key
from model import FORMATIONS, FormationModel, invariants
from model.world.shape import chain_positions

ROOT = Path(__file__).resolve().parents[1]
T_FAIL = 200.0  # long after ten agents have assembled


def assembled(formation: str, *events: dict, n: int = 10, **kwargs) -> FormationModel:
    """n agents join at the leader at t = 0 (a 5/5 line or wedge, a 10-long column), then events."""
    script = [{"t": 0, "arrive": "leader"}] * n + list(events)
    return FormationModel(events=script, formation=formation, rng=0, **kwargs)


def valid(model: FormationModel) -> dict:
    """Run to rest; every invariant holds at the end and after every heal."""
    snap = model.run_to_rest()
    assert invariants.violations(snap) == []
    assert all(h["valid"] for h in snap["heals"]), snap["heals"]
    return snap


def place_of(snap: dict, ident: int) -> tuple[str, int]:
    """(side, index) of a member on the leader's chain."""
    return chain_positions(snap)[ident]


def member_at(snap: dict, side: str, index: int) -> int:
    """The id of the member at (side, index)."""
    return next(i for i, p in chain_positions(snap).items() if p == (side, index))


@pytest.mark.parametrize("formation", FORMATIONS)
def test_a_silent_follower_is_noticed_at_the_beacon_deadline_and_the_gap_closes(formation):
    before = assembled(formation).run_to_rest()
    victim = member_at(before, "right", 2)
    beyond = member_at(before, "right", 3)
    snap = valid(assembled(formation, {"t": T_FAIL, "fail": {"side": "right", "index": 2}}))
    followers = 10 if formation == "column" else 5  # on the right side
    (heal,) = snap["heals"]
    assert heal["agent"] == victim and heal["kind"] == "fail"
    assert victim not in {a["id"] for a in snap["agents"]}
    assert place_of(snap, beyond) == ("right", 2)  # the outward members shifted in one slot
    # Close over the f - i members beyond, Lost over the i - 1 between the gap and the leader
    assert heal["messages"] == followers - 1
    # the deadline (last beacon at 200 + timeout 2.5), then the longer of the two waves
    assert heal["heal_time"] == pytest.approx(2.5 + max(followers - 2, 1))
    assert snap["metrics"]["failures"] == 1 and snap["metrics"]["heal_messages"] == followers - 1


@pytest.mark.parametrize("formation", ("wedge", "line"))
def test_a_silent_leader_is_replaced_by_its_right_follower_which_counts_both_sides(formation):
    before = assembled(formation).run_to_rest()
    right_first = member_at(before, "right", 1)
    snap = valid(assembled(formation, {"t": T_FAIL, "fail": "leader"}))
    (heal,) = snap["heals"]
    assert heal["role"] == "leader"
    assert place_of(snap, right_first) == ("leader", 0)
    # Crown 1, Close over R2..R5 4, census left 5 + reply, census right 4 + reply
    assert heal["messages"] == 1 + 4 + 6 + 5
    assert heal["heal_time"] == pytest.approx(2.5 + 6)
    grew = snap["metrics"]["leader_reassignments"] - before["metrics"]["leader_reassignments"]
    assert (
        grew == 1 and snap["metrics"]["balance_maneuvers"] == before["metrics"]["balance_maneuvers"]
    )


def predicted(kind: str, role: str, before: dict, gone: int, latency: float) -> tuple[int, float]:
    """Heal messages and time by the formulas of docs/protocol.md section 11 (no overlap)."""
    places = chain_positions(before)
    f = {side: sum(1 for s, _ in places.values() if s == side) for side in ("left", "right")}
    deadline = 2.5  # the beacon timeout after a failure on a beacon instant
    start = latency if kind == "leave" else deadline
    if role == "leader":
        f_l, f_r = (f["left"], f["right"]) if f["right"] else (f["right"], f["left"])
        messages = (f_l >= 1) + (f_r - 1) + (f_l + (f_l >= 1)) + (f_r - 1 + (f_r >= 2))
        k = max(f_l, f_r - 1)
        hops = k + (k >= 1)  # a leader with one follower: it takes over, nothing is sent
        notices = (f_l >= 1) + (f_r >= 1)
    else:
        side, i = places[gone]
        f_s = f[side]
        messages = f_s - 1
        hops = max(f_s - i, i - 1)
        notices = 1 + (i < f_s)  # no outer neighbour at the end of a side
    return messages + (notices if kind == "leave" else 0), start + hops * latency


@pytest.mark.parametrize("kind", ["fail", "leave"])
@pytest.mark.parametrize("formation", FORMATIONS)
@pytest.mark.parametrize("n", [2, 3, 4, 5, 8])
@pytest.mark.parametrize("who", ["leader", "right_end", {"side": "right", "index": 1}])
def test_heal_messages_and_time_follow_the_section_11_formulas(kind, formation, n, who):
    latency = 0.5
    before = assembled(formation, n=n - 1, latency=latency).run_to_rest()
    snap = valid(assembled(formation, {"t": T_FAIL, kind: who}, n=n - 1, latency=latency))
    (heal,) = snap["heals"]
    assert (heal["messages"], heal["heal_time"]) == pytest.approx(
        predicted(kind, heal["role"], before, heal["agent"], latency)
    ), (heal, chain_positions(before))


def test_a_lost_leader_with_no_right_follower_hands_its_role_to_the_left_one():
    events = [{"t": 50, "fail": "right_end"}, {"t": 70, "fail": "leader"}]
    before = assembled("line", n=2).run_to_rest()
    left_first = member_at(before, "left", 1)
    snap = valid(assembled("line", *events, n=2))
    assert [a["id"] for a in snap["agents"]] == [left_first]
    assert snap["agents"][0]["role"] == "leader"


def test_a_heal_that_unbalances_the_sides_is_followed_by_a_balance():
    # 5/5 wedge: two right followers fail one after the other (each heal done before the
    # next strikes), the sides become 5/3 and the leader rebalances
    events = [{"t": T_FAIL, "fail": "right_end"}, {"t": T_FAIL + 20, "fail": "right_end"}]
    before = assembled("wedge").run_to_rest()
    snap = valid(assembled("wedge", *events))
    assert snap["metrics"]["balance_maneuvers"] == before["metrics"]["balance_maneuvers"] + 1
    sides = [place_of(snap, a["id"])[0] for a in snap["agents"]]
    assert sides.count("left") == sides.count("right") == 4


def test_a_graceful_leave_needs_no_timeout_and_costs_its_two_notices():
    snap = valid(assembled("wedge", {"t": T_FAIL, "leave": {"side": "right", "index": 2}}))
    (heal,) = snap["heals"]
    assert heal["kind"] == "leave" and snap["metrics"]["leaves"] == 1
    assert heal["messages"] == 2 + 4  # Leave to both neighbours, then Close 3 and Lost 1
    assert heal["heal_time"] == pytest.approx(1 + 3)
    assert snap["metrics"]["messages_by_signal"]["Leave"] == 2


def test_events_during_a_heal_take_effect_at_their_time_and_a_failure_mid_join_strikes_at_once():
    events = [
        {"t": T_FAIL, "fail": {"side": "right", "index": 2}},
        {"t": T_FAIL + 1, "arrive": "leader"},  # while the heal is under way
        {"t": T_FAIL + 100, "arrive": "left_end"},
        {"t": T_FAIL + 100.5, "fail": "leader"},  # while that join's waves travel
    ]
    snap = valid(assembled("wedge", *events))
    first, second = snap["heals"]
    assert snap["joins"][10]["arrival_time"] == T_FAIL + 1  # it did not wait for the heal
    assert first["during"] == "rest"
    assert second["time"] == T_FAIL + 100.5 and second["during"] == "join"


def test_arrive_now_and_order_switch_during_a_heal_act_at_once():
    model = assembled("wedge", {"t": T_FAIL, "fail": "leader"})
    model.run_to_rest(max_time=T_FAIL + 3)  # the beacon deadline has passed: healing
    assert model.failures.healing
    model.arrive_now("leader")
    model.order_switch("line")
    snap = valid(model)
    assert snap["joins"][10]["arrival_time"] == pytest.approx(T_FAIL + 3)
    assert snap["formation"] == "line"


def test_member_departs_leaves_now_at_rest_and_the_agent_is_free_again():
    model = assembled("wedge")
    model.run_to_rest()
    victim = model.members[3]
    with pytest.raises(ValueError, match="member_departs\\(agent 'nobody'\\)"):
        model.member_departs("nobody")
    now = model.time
    model.member_departs(victim)
    assert model.failures.heals[0]["time"] == now  # at rest: it leaves at once
    snap = valid(model)
    assert victim.left_n is None and victim.right_n is None and victim.offset is None
    assert str(victim.public_role) == "free"
    assert victim.unique_id not in {a["id"] for a in snap["agents"]}
    with pytest.raises(ValueError, match=f"member_departs\\(agent {victim.unique_id}\\)"):
        model.member_departs(victim)


def test_member_departs_while_busy_leaves_at_once_and_the_survivors_end_valid():
    model = assembled("wedge")
    model.run_to_rest(max_time=3)
    assert not model.network.idle
    model.member_departs(model.members[1])
    snap = valid(model)
    assert snap["heals"][0]["time"] == 3 and snap["heals"][0]["during"] != "rest"


@pytest.mark.parametrize("target", ("random", "leader", "left_end", "right_end"))
def test_generated_failures_and_leaves_happen_one_at_a_time_after_assembly(target):
    model = FormationModel(
        n_agents=16, arrival_interval=0, failures=3, leaves=2, fail_target=target, rng=5
    )
    snap = valid(model)
    assert [h["kind"] for h in snap["heals"]] == ["fail"] * 3 + ["leave"] * 2
    assert len(snap["agents"]) == 11
    if target == "leader":
        assert {h["role"] for h in snap["heals"]} == {"leader"}
    times = [h["time"] for h in snap["heals"]]
    for h, later in zip(snap["heals"], times[1:], strict=False):
        assert later >= h["time"] + h["heal_time"]
    assert times[0] >= max(j["time"] for j in snap["joins"])


def test_beacons_count_one_per_period_per_member_and_stop_when_it_fails():
    # constant latency 1: the newcomer joins at t = 2, rest at 3 (leader 3 beacons, it 1)
    snap = FormationModel(events=[{"t": 0, "arrive": "leader"}], rng=0).run_to_rest()
    assert snap["metrics"]["time_to_rest"] == 3 and snap["metrics"]["beacons"] == 4
    snap = FormationModel(
        events=[{"t": 0, "arrive": "leader"}, {"t": 10, "fail": "right_end"}], rng=0
    ).run_to_rest()
    # the leader beacons to rest (the deadline 10 + 2.5), the follower from 2 to 10
    assert snap["metrics"]["time_to_rest"] == 12.5 and snap["metrics"]["beacons"] == 12 + 8
    assert "Beacon" not in snap["metrics"]["messages_by_signal"]


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"beacon_period": 0}, "beacon_period 0: expected a number > 0"),
        ({"beacon_timeout": 1.0}, "beacon_timeout 1.0: expected more than beacon_period"),
        ({"failures": -1}, "failures -1: expected an integer >= 0"),
        ({"leaves": 1.5}, "leaves 1.5: expected an integer >= 0"),
        ({"fail_target": "middle"}, "fail_target 'middle': expected one of random, leader"),
        ({"failures": 3, "leaves": 3}, "6 failures and leaves for 5 arrivals"),
        ({"n_agents": None, "events": [{"t": 1, "fail": "leader"}]}, "1 failures and leaves"),
        ({"n_agents": None, "events": [{"t": 1, "fail": "middle"}]}, "events[0].fail 'middle'"),
        ({"n_agents": None, "events": [{"t": 1, "leave": {"side": "up"}}]}, "leave.side 'up'"),
    ],
)
def test_bad_failure_parameters_are_one_line_value_errors(kwargs, fragment):
    params = {"n_agents": 6, **kwargs}
    with pytest.raises(ValueError) as excinfo:
        FormationModel(**params)
    assert fragment in str(excinfo.value) and "\n" not in str(excinfo.value)


#: Arrivals at any member and time, failures and leaves (no more than the arrivals) at any
#: time, switches, message loss.
FAILURE_SCRIPTS = scripts(arrivals=(1, 30), departures=(0, None), losses=FAULT_LOSSES)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=FAILURE_SCRIPTS, seed=st.integers(0, 2**31 - 1))
def test_random_failures_and_leaves_at_any_time_with_loss_still_end_valid(scenario, seed):
    snap = valid(FormationModel(rng=seed, **scenario))
    lost = sum(1 for e in scenario["events"] if "fail" in e or "leave" in e)
    assert len(snap["heals"]) == lost
    m = snap["metrics"]
    members = 1 + m["joins"] - (lost - m["free_failures"]) - m["dissolved"] + m["reseeds"]
    assert len(snap["agents"]) == members
    assert m["partitions"] == 0


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=FAILURE_SCRIPTS, seed=st.integers(0, 2**31 - 1))
def test_the_same_failure_scenario_and_seed_give_the_same_snapshot(scenario, seed):
    first = FormationModel(rng=seed, **scenario).run_to_rest()
    again = FormationModel(rng=seed, **scenario).run_to_rest()
    assert json.dumps(first, sort_keys=True) == json.dumps(again, sort_keys=True)


def test_the_failures_sweep_asks_for_fail_leave_leader_fail_and_loss_runs_and_records_them():
    sweep = load_sweep(ROOT / "batch/sweeps/failures.toml")
    assert len(sweep.seeds) == 100
    runs = list(sweep.runs())
    configs = {(dict(r.params)["failures"], dict(r.params)["leaves"]) for r in runs}
    assert configs == {(0, 0), (3, 0), (0, 3), (3, 3)}
    assert {dict(r.params)["fail_target"] for r in runs} == {"random", "leader"}
    assert {dict(r.params)["loss"] for r in runs} == {0.0, 0.05}
    spec = next(r for r in runs if dict(r.params)["failures"] == 3 and dict(r.params)["loss"])
    row = run_one(spec)["run"]
    for column in METRIC_COLUMNS:
        assert column in row
    assert row["violations"] == "" and row["failures"] == 3 and row["heals_valid"] == 3
    assert row["resends"] > 0 and row["acks"] > 0 and row["msg_close"] > 0


def test_the_failure_keywords_at_their_defaults_keep_the_run_keys_of_earlier_sweeps():
    smoke = next(load_sweep(ROOT / "batch/sweeps/smoke.toml").runs())
    earlier = {k: v for k, v in smoke.params if k not in LATER_KEYWORDS}
    assert smoke.key == run_key(earlier, smoke.seed)
    lossy = next(
        r for r in load_sweep(ROOT / "batch/sweeps/failures.toml").runs() if r.kwargs["loss"]
    )
    assert lossy.key != run_key({k: v for k, v in lossy.params if k != "loss"}, lossy.seed)


def test_the_failure_scenario_runs_from_the_command_line():
    done = run_cli("run", "--scenario", "scenarios/failures.json", "--json")
    assert done.returncode == 0, done.stderr
    snap = json.loads(done.stdout)
    assert invariants.violations(snap) == []
    assert snap["metrics"]["failures"] == 5 and snap["metrics"]["leaves"] == 2
