"""``python -m model verify --faults K``: a failure or leave at every reachable state (issue 17).

The small form of the fault exploration runs here: each case must hold every property and
reproduce its rows of docs/verification.md. A deliberately broken predicate of
``model.failures``, swapped in only inside a test, must be caught with a trace that
``python -m model run --scenario`` replays.
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from helpers import ROOT, run_cli

from model.io import cli
from model.modes.failures import Failures
from model.protocol.state import Formation
from model.verify import docs, trace
from model.verify.case import make_case
from model.verify.cases import SMALL_FAULT_MAX_STATES, pattern_case, sweep
from model.verify.explore import explore
from model.verify.properties import verdicts
from model.verify.world import World

DOC = ROOT / "docs" / "verification.md"


def _status(result) -> dict[str, str]:
    return {v.name: v.status for v in verdicts(result)}


@pytest.fixture(scope="module")
def small_record() -> docs.Record:
    return docs.run_sweep("small", None, None, faults=1)


def _results(record: docs.Record):
    return [r for s in record.sections for r in s.results]


@pytest.mark.parametrize("name", [c.name() for c in sweep("small", 1)[0].cases])
def test_every_property_holds_with_one_fault_at_any_state(small_record, name):
    result = next(r for r in _results(small_record) if r.case.name() == name)
    assert result.complete
    assert result.terminals and result.states > 100
    assert set(_status(result).values()) == {"holds"}, verdicts(result)


def test_the_small_fault_sweep_reproduces_its_rows_in_the_docs(small_record):
    text = DOC.read_text(encoding="utf-8")
    for result in _results(small_record):
        assert docs.without_time(docs.row(result)) in text, result.case.name()


def test_faults_strike_at_every_state_and_the_budget_holds():
    world = World(replace(pattern_case(Formation.WEDGE, 2, ("leader",)), faults=1))
    first = world.fault_transitions()
    ids = sorted({a.unique_id for a in world.model.members})
    assert [t for t in first if t[1] == "leave"] == [("fault", "leave", i) for i in ids]
    world.apply(("event", 0, ()))  # the newcomer meets the leader: it may fail too
    newcomer = next(a.unique_id for a in world.agents if a.unique_id not in ids)
    assert ("fault", "fail", newcomer) in world.fault_transitions()
    world.apply(("fault", "fail", ids[0]))
    assert world.fault_transitions() == []  # one fault per path
    assert world.timers and [t for t in world.enabled() if t[0] == "timer"]
    assert world.model.failures.is_gone(world.by_id[ids[0]])


def test_a_member_alone_is_not_struck():
    world = World(replace(pattern_case(Formation.LINE, 1, ("leader",)), faults=1))
    assert world.fault_transitions() == []
    world.apply(("event", 0, ()))
    (newcomer,) = (a.unique_id for a in world.agents if a not in world.model.members)
    assert world.fault_transitions() == [("fault", "fail", newcomer)]  # only the newcomer


def test_the_timed_events_run_in_time_order():
    world = World(replace(pattern_case(Formation.WEDGE, 3, ("leader",)), faults=1))
    world.apply(("fault", "fail", world.model.leader_agent.unique_id))
    times = []
    while world.timers:
        times.append(world.timers[0][0])
        world.apply(world.timer_transitions()[0])
    assert times == sorted(times) and len(times) >= 1
    assert world.model.time == times[-1]


def test_a_heal_that_trusts_every_link_is_caught_and_replayed(monkeypatch, tmp_path, capsys):
    """Broken on purpose: a link with mail lost on it taken for clean (healed locally)."""
    monkeypatch.setattr(Failures, "_link_clean", lambda self, gone, agent: True)
    case = replace(pattern_case(Formation.WEDGE, 2, ("leader",)), faults=1)
    result = explore(case, reduced=False, max_states=SMALL_FAULT_MAX_STATES, time_limit=120)
    status = _status(result)
    assert status["valid rest"] == "FAILS" and status["no deadlock"] == "FAILS"
    path = tmp_path / "cx.json"
    flags = ["--faults", "1", "--quiet", "--save-trace", str(path)]
    code = cli.main(["verify", "--formation", "wedge", "--base", "2", "--arrive", "leader", *flags])
    assert code == 1
    out = capsys.readouterr().out
    assert "counterexample for 'no deadlock'" in out and "fail " in out
    saved = json.loads(path.read_text(encoding="utf-8"))
    assert saved["faults"] == 1
    assert any(step[0] == "fault" for step in saved["delivery_order"])
    world, lines, _ = trace.replay(path)
    assert len(lines) == len(saved["delivery_order"])
    assert any(world.model.failures.is_gone(a) for a in world.agents)


def test_the_fault_steps_round_trip_as_json():
    for step in (("fault", "leave", 2), ("timer", (1, 3)), ("timer", ())):
        assert trace.from_json(trace.to_json(step), "step") == step
    with pytest.raises(ValueError, match="expected"):
        trace.from_json(["fault", "explode", 2], "step")


def test_the_faults_flag_is_checked():
    with pytest.raises(ValueError, match="faults 3"):
        make_case("wedge", 1, [{"t": 0, "arrive": "leader"}], 3)
    done = run_cli("verify", "--arrive", "leader", "--faults", "0")
    assert done.returncode == 2 and "--faults 0: expected 1 to 2" in done.stderr


def test_the_documented_command_runs():
    done = run_cli("verify", "--formation", "wedge", "--arrive", "leader", "--faults", "2")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "reduction none" in done.stdout and "valid rest        holds" in done.stdout
