"""The rule table mirrors Tables 3.2-3.4, names only known actions, and every row can fire."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from helpers import random_events

from model import FormationModel
from model.protocol.actions import ACTIONS, PREDICATES
from model.protocol.controller import select
from model.protocol.messages import Message
from model.protocol.rules import TABLE
from model.protocol.state import Signal

THESIS = Path(__file__).resolve().parents[2] / "shared/thesis/self-organization-formation-2008.txt"
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
TABLE_32 = set(["b", "c", "d", "e", "f", "g", "h", "i", "j", "o", "l", "m", "p", "q", "s", "t"])
TABLE_33 = set(["k", "n", "v", "u", "x", "w", "y", "z", "r"])
TABLE_34 = {f"a{i}" for i in range(1, 10)} | {f"b{i}" for i in range(1, 8)}


def test_every_firing_label_of_the_thesis_has_a_row():
    labels = {rule.label for rule in TABLE}
    assert labels >= TABLE_32 | TABLE_33 | TABLE_34


def test_the_thesis_text_lists_the_same_labels():
    if not THESIS.exists():
        pytest.skip("the thesis copy lives beside the repository (../shared), not in it")
    text = THESIS.read_text(encoding="utf-8")
    listed = set()
    for line in text.splitlines():
        cells = line.split("\t")
        if len(cells) >= 3 and re.fullmatch(
            r"[a-z][0-9]?(, ?[a-z][0-9]?| ,[a-z])*", cells[1].strip()
        ):
            listed |= {c.strip() for c in re.split(r",", cells[1]) if c.strip()}
    assert listed == TABLE_32 | TABLE_33 | TABLE_34


def test_added_rows_are_marked_and_explained():
    for rule in TABLE:
        thesis = rule.label.rstrip("'").split("·")[0] in TABLE_32 | TABLE_33 | TABLE_34
        assert thesis or rule.label.startswith("x"), rule.label
        assert rule.source, f"row {rule.label} has no source"
        if not thesis:
            assert rule.source.startswith("added"), rule.label


def test_rows_name_only_known_actions_predicates_and_state_variables():
    for rule in TABLE:
        for action in rule.actions:
            assert action in ACTIONS, (rule.label, action)
        for cond in rule.conds:
            assert cond.lstrip("!") in PREDICATES, (rule.label, cond)
        for name in (*rule.when, *rule.updates):
            assert name in {"F", "R", "SF", "A", "RN", "B"}, (rule.label, name)


#: Failure scenarios that, between them, fire every heal row (x20-x35).
FAILURE_SCENARIOS = (
    # the shipped one: follower and leader failures and leaves, an end failure, rejoins
    (FormationModel.from_scenario, (SCENARIOS / "failures.json",), {}),
    # a leader with no right follower fails: its left follower takes over (x26)
    (
        FormationModel,
        (),
        {
            "formation": "line",
            "events": [
                {"t": 0, "arrive": "leader"},
                {"t": 0, "arrive": "leader"},
                {"t": 20, "fail": "right_end"},
                {"t": 40, "fail": "leader"},  # once the first heal is done
            ],
        },
    ),
    # random latencies: a Close overtakes the Leave notice it answers (x21)
    (
        FormationModel,
        (),
        {
            "formation": "line",
            "latency_model": "exponential",
            "events": [{"t": 0, "arrive": "leader"}] * 6
            + [{"t": 50, "leave": {"side": "right", "index": 1}}, {"t": 50, "leave": "leader"}],
        },
    ),
)


def test_every_row_fires_on_the_reference_scenarios():
    fired = set()
    for seed in (89, 102, 12):
        formation, events, latency_model = random_events(seed)
        model = FormationModel(
            events=events, formation=formation, latency_model=latency_model, rng=seed
        )
        model.run_to_rest()
        fired |= set(model.controller.fired)
    for build, args, kwargs in FAILURE_SCENARIOS:
        model = build(*args, rng=0, **kwargs)
        model.run_to_rest()
        fired |= set(model.controller.fired)
    # faults mid-operation (x36-x41): drawn by a random search, kept in tests/fault_cases.json
    for case in json.loads((Path(__file__).parent / "fault_cases.json").read_text()):
        params = dict(case)
        model = FormationModel(rng=params.pop("seed"), **params)
        model.run_to_rest()
        fired |= set(model.controller.fired)
    assert fired == {rule.label for rule in TABLE}


def test_a_free_agent_that_discovers_a_member_asks_it_for_its_role():
    model = FormationModel(events=[], formation="wedge", rng=0)
    leader = model.leader_agent
    from model.protocol.agents import FormationAgent

    free = FormationAgent(model, leader.position + 3)
    rule = select(free, Message(Signal.DISCOVERED, leader, free, ("join", 0)))
    assert rule.label == "b"
    assert rule.outputs == ((Signal.REQUEST_INFO, "met"),)


def test_the_leader_answers_b_a_right_follower_c_a_left_follower_d():
    model = FormationModel(
        events=[{"t": 0, "arrive": "leader"}, {"t": 20, "arrive": "leader"}], rng=0
    )
    model.run_to_rest()  # two right joins: a balance makes the old leader a left follower
    from model.protocol.agents import FormationAgent

    asker = FormationAgent(model, model.leader_agent.position + 3)
    answers = {}
    for agent in model.members:
        req = Message(Signal.REQUEST_INFO, asker, agent, ("join", 9))
        rule = select(agent, req)
        answers[str(agent.public_role)] = rule.outputs[0][0] if rule.label in "cde" else rule.label
    assert answers["leader"] in (Signal.ANSWER_B, "x5")
    assert answers["left_follower"] is Signal.ANSWER_D
    assert answers["right_follower"] is Signal.ANSWER_C
