"""Faults at any moment (docs/protocol.md section 11): a member fails or leaves mid-operation.

Each directed case strikes the agent that is relaying, or waiting on, one kind of message at
the moment that message is in flight; the hypothesis tests draw fault times anywhere. After
the last fault the survivors must come to rest as one valid formation of the ordered shape.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import FAULT_LOSSES, scripts

from model import FormationModel
from model.protocol.state import Signal
from model.world import invariants

FORMATIONS = ("line", "column", "wedge")


def one_formation(snap: dict, shape: str | None = None) -> None:
    """Exactly one valid formation: every invariant, no piece left, the ordered shape."""
    assert invariants.violations(snap) == [], snap["heals"]
    assert snap["metrics"]["partitions"] == 0
    assert all(h["valid"] for h in snap["heals"]), snap["heals"]
    if shape is not None:
        assert snap["formation"] == shape


def scenario(shape: str, switch: str | None = None) -> dict:
    """Ten agents arrive close together (joins and balances overlap), maybe one switch order."""
    mix = ("leader", "random", "left_end")
    events = [{"t": float(k // 3), "arrive": mix[k % 3]} for k in range(10)]
    if switch is not None:
        events.append({"t": 4.0, "switch": switch})
    return {"formation": shape, "events": events, "latency_model": "uniform"}


def message_in_flight(params: dict, signal: Signal) -> tuple[int, dict]:
    """A seed and the middle message of this signal between two agents in its fault-free run."""
    for seed in range(3, 13):
        model = FormationModel(rng=seed, trace=True, **params)
        model.run_to_rest()
        found = [
            r for r in model.network.trace if r["signal"] == str(signal) and r["from"] is not None
        ]
        if found:
            return seed, found[len(found) // 2]
    raise AssertionError(f"no run sends {signal}")


def strike(params: dict, record: dict, who: str, kind: str, seed: int) -> dict:
    """Re-run, stop while the message is in flight and strike its sender or receiver."""
    model = FormationModel(rng=seed, **params)
    middle = (record["sent_at"] + record["due"]) / 2
    model.run_to_rest(max_time=middle)
    agent = next(a for a in model.agents if a.unique_id == record[who])
    if model.failures.is_gone(agent) or (agent not in model.members and agent.meeting is None):
        pytest.skip("the agent is no longer there to strike")
    if kind == "leave" and agent not in model.members:
        pytest.skip("a newcomer has nothing to leave")
    if len(model.members) < 2 and agent in model.members:
        pytest.skip("the last member cannot be struck")
    (model.member_fails if kind == "fail" else model.member_departs)(agent)
    heal = model.failures.heals[-1]
    assert heal["time"] == model.time and heal["during"] != "rest"
    return model.run_to_rest()


#: What is in flight when the fault strikes, and in which run (shape, switch order).
IN_FLIGHT = [
    (Signal.REQUEST_INFO, "wedge", None),  # the member met, mid-negotiation (and the newcomer)
    (Signal.SPLIT, "line", None),  # a member splicing a newcomer in
    (Signal.SPLIT_ACK, "wedge", None),
    (Signal.ANSWER_C, "wedge", None),  # the newcomer before its place is settled
    (Signal.L_FORWARD, "wedge", None),  # relaying a join wave
    (Signal.R_MOVE, "line", None),
    (Signal.R_BALANCE, "wedge", None),  # the leader mid-handover (k sent, u not yet fired)
    (Signal.LR_UPDATE, "wedge", None),
    (Signal.HOLD, "wedge", "line"),  # the leader mid-switch, holding
    (Signal.HELD, "line", "wedge"),
    (Signal.W_SWITCH, "line", "wedge"),  # relaying a switch wave
    (Signal.C_SWITCH, "wedge", "column"),
    (Signal.L_SWITCH, "column", "line"),
    (Signal.LINK, "column", "wedge"),
]


@pytest.mark.parametrize("kind", ["fail", "leave"])
@pytest.mark.parametrize("who", ["from", "to"])
@pytest.mark.parametrize(("signal", "shape", "switch"), IN_FLIGHT)
def test_a_fault_mid_relay_ends_in_one_valid_formation(signal, shape, switch, who, kind):
    params = scenario(shape, switch)
    seed, record = message_in_flight(params, signal)
    snap = strike(params, record, who, kind, seed)
    one_formation(snap, switch or shape)


@pytest.mark.parametrize("shape", FORMATIONS)
def test_a_failure_during_a_heal_and_two_at_once_end_in_one_formation(shape):
    events = scenario(shape)["events"] + [
        {"t": 60.0, "fail": "leader"},
        {"t": 61.0, "fail": {"side": "right", "index": 1}},  # during the first heal
        {"t": 90.0, "fail": "left_end"},
        {"t": 90.0, "fail": "right_end"},  # two at once, not adjacent
        {"t": 120.0, "fail": {"side": "right", "index": 1}},
        {"t": 120.0, "fail": {"side": "right", "index": 2}},  # two at once, adjacent
    ]
    snap = FormationModel(formation=shape, events=events, rng=1).run_to_rest()
    one_formation(snap, shape)
    assert snap["metrics"]["failures"] == 6


def test_member_fails_refuses_what_is_not_there():
    model = FormationModel(n_agents=3, arrival_interval=1.0, rng=0)
    model.run_to_rest()
    with pytest.raises(ValueError, match=r"member_fails\(agent 'nobody'\)"):
        model.member_fails("nobody")
    victim = model.members[1]
    model.member_fails(victim)
    with pytest.raises(ValueError, match=rf"member_fails\(agent {victim.unique_id}\)"):
        model.member_fails(victim)


#: Arrivals at random gaps, one to four faults at any real time over them, switches, latency,
#: loss.
ANYTIME_SCRIPTS = scripts(arrivals=(2, 24), departures=(1, 4), losses=FAULT_LOSSES)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=ANYTIME_SCRIPTS, seed=st.integers(0, 2**31 - 1))
def test_faults_at_any_time_end_in_one_formation_of_the_ordered_shape(params, seed):
    snap = FormationModel(rng=seed, **params).run_to_rest()
    switches = [e["switch"] for e in params["events"] if "switch" in e]
    one_formation(snap, switches[-1] if switches else params["formation"])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    shape=st.sampled_from(FORMATIONS),
    n=st.integers(6, 40),
    target=st.sampled_from(["random", "leader", "left_end", "right_end", "newcomer"]),
    failures=st.integers(0, 3),
    leaves=st.integers(0, 2),
    interval=st.sampled_from([0.0, 0.5, 2.0]),
    loss=st.sampled_from([0.0, 0.1]),
    seed=st.integers(0, 2**31 - 1),
)
def test_fail_at_assembly_strikes_during_the_joins_and_ends_in_one_formation(
    shape, n, target, failures, leaves, interval, loss, seed
):
    model = FormationModel(
        n_agents=n, formation=shape, arrival_interval=interval, failures=failures,
        leaves=leaves, fail_target=target, fail_at="assembly", loss=loss, rng=seed,
    )  # fmt: skip
    snap = model.run_to_rest()
    one_formation(snap, shape)
    assert len(snap["heals"]) == failures + leaves


def test_fail_at_is_checked_in_one_line():
    with pytest.raises(ValueError, match="fail_at 'later': expected one of rest, assembly"):
        FormationModel(n_agents=3, failures=1, fail_at="later")
    with pytest.raises(ValueError, match="fail_at 'assembly' with mode 'spatial'"):
        FormationModel(n_agents=3, failures=1, fail_at="assembly", mode="spatial")


REGRESSIONS = json.loads((Path(__file__).parent / "fault_regressions.json").read_text())


@pytest.mark.parametrize("case", REGRESSIONS, ids=[f"{c['seed']}" for c in REGRESSIONS])
def test_the_runs_a_random_search_found_broken_now_end_valid(case):
    """Each ended invalid or raised before its fix (the note says which bug it caught; 11 of
    the 16 still fail on commit 2a146b7, the other three were fixed before it)."""
    params = {k: v for k, v in case.items() if k not in ("seed", "caught")}
    snap = FormationModel(rng=case["seed"], **params).run_to_rest()
    switches = [e["switch"] for e in params["events"] if "switch" in e]
    one_formation(snap, switches[-1] if switches else params["formation"])


def test_two_pieces_are_reported_with_their_members_and_why():
    model = FormationModel(n_agents=6, arrival_interval=1.0, formation="line", rng=0)
    model.run_to_rest()
    assert "partition" not in model.snapshot()
    # cut the chain by hand, as no rule would: the snapshot must not show one formation
    end = model.engine.walk("right", 6)
    inner = end.left_n
    inner.right_n = end.left_n = None
    snap = model.snapshot()
    assert snap["metrics"]["partitions"] == 2
    assert sorted(map(len, snap["partition"]["pieces"])) == [1, 5]
    assert "2 chains with no link between them" in snap["partition"]["why"]
    assert invariants.violations(snap)
