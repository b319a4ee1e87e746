"""``python -m model verify``: every delivery order of small formations, and the checker's teeth.

The small sweep runs here and must reproduce its rows of docs/verification.md; a deliberately
broken rule row, swapped in only inside a test, must be caught with a counterexample that
``python -m model run --scenario`` replays.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from helpers import ROOT, run_cli
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from model.io import cli
from model.protocol import compiled
from model.protocol.rules import TABLE, rows_for
from model.protocol.state import Formation
from model.verify import docs, fingerprint
from model.verify.case import make_case
from model.verify.cases import SMALL_CASE_LIMIT, SMALL_MAX_STATES, pattern_case, sweep
from model.verify.explore import explore
from model.verify.properties import confluence, differences, verdicts
from model.verify.world import World, independent

DOC = ROOT / "docs" / "verification.md"


def _status(result) -> dict[str, str]:
    return {v.name: v.status for v in verdicts(result)}


def _explore(case, **flags):
    """The explorer within the small sweep's caps: a search that does not finish fails."""
    result = explore(case, max_states=SMALL_MAX_STATES, time_limit=SMALL_CASE_LIMIT, **flags)
    assert result.complete, f"{case.name()}: stopped at the cap ({result.states} states)"
    return result


@pytest.fixture(scope="module")
def small_record() -> docs.Record:
    return docs.run_sweep("small", None, None)


def test_every_property_holds_in_every_small_case(small_record):
    for section in small_record.sections:
        for result in section.results:
            assert result.complete, result.case.name()
            assert set(_status(result).values()) == {"holds"}, (
                result.case.name(),
                verdicts(result),
            )
            assert result.terminals, result.case.name()


def test_the_small_sweep_reproduces_its_rows_in_the_docs(small_record):
    text = DOC.read_text(encoding="utf-8")
    documented = {docs.without_time(line) for line in text.splitlines() if line.startswith("| ")}
    for section in small_record.sections:
        assert f"### {section.section.title}" in text
        for result in section.results:
            row = docs.without_time(docs.row(result))
            assert row in documented, f"{row}: run python -m model verify --sweep full ..."


CROSS = [
    pattern_case(Formation.WEDGE, 2, ("leader", "R1")),
    pattern_case(Formation.LINE, 1, ("leader", "leader", "leader")),
    pattern_case(Formation.COLUMN, 2, ("leader", "leader"), Formation.LINE),
    pattern_case(Formation.WEDGE, 1, ("leader", "leader"), Formation.COLUMN),
    pattern_case(Formation.COLUMN, 3, ("leader", "R1")),  # (was "L1": the leader, issue 30)
]


@pytest.mark.parametrize("case", CROSS, ids=lambda c: c.name())
def test_the_reduced_search_agrees_with_the_plain_one(case):
    plain, reduced = _explore(case, reduced=False), _explore(case, reduced=True)
    assert docs.same(plain, reduced), docs.cross_check_line(plain, reduced)
    assert reduced.executed <= plain.executed


def test_deliveries_to_different_receivers_commute():
    """The independence the sleep sets rely on, checked on every state of a small case."""
    case = pattern_case(Formation.WEDGE, 3, ("leader", "L1"))
    world = World(case)
    frontier, seen, checked = [world.save()], {world.key()}, 0
    while frontier:
        assert len(seen) <= SMALL_MAX_STATES
        state = frontier.pop()
        world.restore(state)
        enabled = world.enabled()
        for a in enabled:
            for b in enabled:
                if a < b and independent(a, b):
                    keys = []
                    for first, second in ((a, b), (b, a)):
                        world.restore(state)
                        world.apply(first)
                        assert second in world.enabled()
                        world.apply(second)
                        keys.append(world.key())
                    assert keys[0] == keys[1], (a, b)
                    checked += 1
        for t in enabled:
            world.restore(state)
            world.apply(t)
            if world.key() not in seen:
                seen.add(world.key())
                frontier.append(world.save())
    assert len(seen) == _explore(case).states  # every reachable state was checked
    assert checked > 50


def _swap_row(monkeypatch, label: str, **changes) -> None:
    """Replace one row of the compiled table by a changed copy, for this test only."""
    old = next(r for r in TABLE if r.label == label)
    new = dataclasses.replace(old, **changes)
    monkeypatch.setitem(compiled.COMPILED, id(new), compiled.compile_rule(new))
    for sig in old.signals:
        rows = tuple(new if r is old else r for r in rows_for(sig))
        monkeypatch.setitem(compiled.SELECT_ALL, sig, compiled.compile_selector(rows))
        unblocked = tuple(r for r in rows if "DEFER" not in r.actions)
        monkeypatch.setitem(compiled.SELECT_UNBLOCKED, sig, compiled.compile_selector(unblocked))


def _drop_row(monkeypatch, label: str) -> None:
    """Take one row out of the compiled table, for this test only."""
    old = next(r for r in TABLE if r.label == label)
    for sig in old.signals:
        rows = tuple(r for r in rows_for(sig) if r is not old)
        monkeypatch.setitem(compiled.SELECT_ALL, sig, compiled.compile_selector(rows))
        unblocked = tuple(r for r in rows if "DEFER" not in r.actions)
        monkeypatch.setitem(compiled.SELECT_UNBLOCKED, sig, compiled.compile_selector(unblocked))


def test_a_mutant_that_blows_up_the_state_space_fails_at_the_cap(monkeypatch):
    # Without row x3 a member splicing a newcomer in no longer holds its inner mail: the
    # search of a small case ran past 560 s before the small sweep had caps (issue 30).
    _drop_row(monkeypatch, "x3")
    section = sweep("small")[0]
    case = pattern_case(Formation.COLUMN, 2, ("leader", "leader"))
    assert case in section.cases and section.max_states == SMALL_MAX_STATES
    result = docs.search(section, case)
    assert not result.complete and result.states == SMALL_MAX_STATES
    assert result.seconds < SMALL_CASE_LIMIT
    assert "unknown" in _status(result).values()  # the sweep's check fails on it


def _verify(tmp_path: Path, *flags: str) -> tuple[int, str, Path]:
    trace = tmp_path / "counterexample.json"
    args = cli.build_parser().parse_args(["verify", *flags, "--quiet", "--save-trace", str(trace)])
    from model.verify.cli import cmd_verify

    return cmd_verify(args), str(trace), trace


def test_a_leader_that_stops_counting_is_caught_and_replayed(monkeypatch, tmp_path, capsys):
    # Row j without COUNT: the leader never learns of right joins, so it never balances.
    _swap_row(monkeypatch, "j", actions=("F", "RNSA", "CROSS"))
    code, _, trace = _verify(tmp_path, "--arrive", "leader", "--arrive", "leader")
    out = capsys.readouterr().out
    assert code == 1
    assert "valid rest        FAILS" in out and "differ by more than one" in out
    assert "counterexample for 'valid rest'" in out
    saved = json.loads(trace.read_text())
    assert saved["delivery_order"] and saved["events"]
    # The user's replay command runs the forced order and shows the broken formation.
    assert cli.main(["run", "--scenario", str(trace)]) == 1
    replay = capsys.readouterr().out
    assert "0 left and 2 right followers differ by more than one" in replay
    assert "deliver L-forward" in replay


def test_a_missing_row_is_a_gap_with_its_trace(monkeypatch, tmp_path, capsys):
    # Row s answering only in a line: an R-move reaching a wedge follower has no row.
    _swap_row(monkeypatch, "s", when={**TABLE[0].when, "SF": "in_formation", "F": "line"})
    code, _, trace = _verify(tmp_path, "--base", "2", "--arrive", "leader")
    out = capsys.readouterr().out
    assert code == 1
    assert "no gap            FAILS" in out and "no rule for R-move" in out
    assert "<- fails here" in out
    assert cli.main(["run", "--scenario", str(trace)]) == 1
    assert "gap in the rules: no rule for R-move" in capsys.readouterr().out


def test_without_the_broken_row_the_same_case_holds(capsys, tmp_path):
    code, _, trace = _verify(tmp_path, "--arrive", "leader", "--arrive", "leader")
    assert code == 0
    assert not trace.exists()
    out = capsys.readouterr().out
    assert out.count(" holds ") == 5 and "confluent" in out


def test_the_documented_command_prints_the_summary():
    done = run_cli(
        "verify",
        "--formation",
        "line",
        "--base",
        "2",
        "--arrive",
        "leader",
        "--arrive",
        "R1",
        "--switch",
        "wedge@1",
        "--cross-check",
    )
    assert done.returncode == 0, done.stderr
    assert "plain and reduced searches agree" in done.stdout
    assert "case        line 2+[leader,R1]@0 ->wedge@1: 4 agents" in done.stdout
    for name in ("no gap", "no deadlock", "no livelock", "bounded channels", "valid rest"):
        assert f"{name:<17} holds" in done.stdout


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--arrive", "nobody"], "--arrive 'nobody'"),
        (["--base", "0", "--arrive", "leader"], "base 0: expected an integer >= 1"),
        (["--switch", "wedge@1"], "already 'wedge'"),
        (["--arrive", "leader", "--max-states", "0"], "--max-states 0"),
        (["--sweep", "small", "--arrive", "leader"], "--sweep cannot be used"),
        (["--write-docs", "x.md", "--arrive", "leader"], "--write-docs needs --sweep or --net"),
        (["--scenario", "no/such.json"], "cannot read"),
        # members that do not exist: the walk used to take the leader (issue 30)
        (["--formation", "column", "--base", "2", "--arrive", "L1"], "column of 2 has no such"),
        (["--formation", "line", "--base", "2", "--arrive", "L1"], "line of 2 has no such"),
        (["--base", "3", "--arrive", "R2"], "wedge of 3 has no such member"),
        (["--base", "2", "--arrive", "leader", "--arrive", "R1@5"], "only at the first instant"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(flags, message, capsys):
    assert cli.main(["verify", *flags]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_scenario_file_is_explored(tmp_path, capsys):
    scenario = tmp_path / "case.json"
    scenario.write_text(
        json.dumps(
            {
                "formation": "column",
                "base": 2,
                "events": [
                    {"t": 0, "arrive": "leader"},
                    {"t": 0, "arrive": {"side": "right", "index": 1}},
                    {"t": 5, "switch": "wedge"},
                ],
            }
        )
    )
    assert cli.main(["verify", "--scenario", str(scenario), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "case        column 2+[leader,R1]@0 ->wedge@5: 4 agents" in out
    assert "valid rest        holds" in out


def test_a_forced_order_that_does_not_apply_is_refused(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(
        json.dumps(
            {
                "formation": "wedge",
                "events": [{"t": 0, "arrive": "leader"}],
                "delivery_order": [["deliver", 7, 0]],
            }
        )
    )
    done = run_cli("run", "--scenario", bad)
    assert done.returncode == 2
    assert "delivery_order[0] ['deliver', 7, 0]: not possible here" in done.stderr


def test_the_sweeps_are_named():
    assert [s.title for s in sweep("small")] == [
        "Concurrent joins, up to 4 agents",
        "One switch during the joins, up to 3 agents",
    ]
    full = sweep("full")
    assert len(full) == 6 and full[:2] == sweep("small")
    # the six switches, each during the joins of every 3-agent pattern of its first shape
    switched = {(c.formation, c.events[-1].switch) for c in full[1].cases}
    assert len(switched) == 6


def test_a_switch_between_two_arrivals_is_named_apart_from_one_after_both():
    between = make_case("wedge", 1, [_at(0, "leader"), _sw(1, "line"), _at(2, "leader")])
    after = make_case("wedge", 1, [_at(0, "leader"), _at(2, "leader"), _sw(3, "line")])
    assert between.name() == "wedge 1+[leader@0,leader@2] ->line@1"
    assert after.name() == "wedge 1+[leader@0,leader@2] ->line@3"


def _at(t: float, who: object) -> dict:
    return {"t": t, "arrive": who}


def _sw(t: float, shape: str) -> dict:
    return {"t": t, "switch": shape}


EVENT = st.one_of(
    st.builds(_at, st.sampled_from([0.0, 1.0, 2.5]), st.sampled_from(["leader", "random"])),
    st.builds(_at, st.just(0.0), st.sampled_from([{"side": "right", "index": 1}])),
    st.builds(_sw, st.sampled_from([0.5, 1.0, 3.0]), st.sampled_from(["line", "column"])),
)


@settings(max_examples=200, deadline=None)
@given(st.lists(EVENT, min_size=1, max_size=4), st.lists(EVENT, min_size=1, max_size=4))
def test_case_names_tell_cases_apart(first, second):
    """Two different cases never print the same name (times included)."""
    cases = []
    for events in (first, second):
        try:
            cases.append(make_case("wedge", 2, sorted(events, key=lambda e: e["t"])))
        except ValueError:
            assume(False)  # (a switch to the shape already ordered, say)
    a, b = cases
    assert (a.name() == b.name()) == (a == b), (a.name(), b.name())


def test_the_confluence_of_a_fault_case_names_the_sizes():
    # It said "they differ in which side holds the extra member" for every case (issue 30).
    case = pattern_case(Formation.WEDGE, 1, ("leader",), Formation.COLUMN)
    text = confluence(_explore(dataclasses.replace(case, faults=1), reduced=False))
    assert "column L0 R0, column L0 R1" in text
    assert "they differ in size (1 to 2 agents: the faults took agents out)" in text
    assert "extra member" not in text


def _formation(left: int, right: int) -> tuple:
    slots = [("leader", 0.0, 0.0)]
    slots += [("left_follower", -1.0 - k, 0.0) for k in range(left)]
    slots += [("right_follower", 1.0 + k, 0.0) for k in range(right)]
    return ("wedge", tuple(sorted(slots)))


@given(st.sets(st.tuples(st.integers(0, 3), st.integers(0, 3)), min_size=2, max_size=5))
def test_the_confluence_message_follows_the_formations(splits):
    found = sorted(_formation(left, right) for left, right in splits)
    text = differences(found, faults=1)
    sizes = {left + right for left, right in splits}
    assert ("in size" in text) == (len(sizes) > 1)
    by_size = {n: [s for s in splits if sum(s) == n] for n in sizes}
    uneven = [s for group in by_size.values() if len(group) > 1 for s in group]
    assert ("extra member" in text) == (bool(uneven) and all(abs(a - b) <= 1 for a, b in uneven))
    assert ("split between the sides" in text) == any(abs(a - b) > 1 for a, b in uneven)


def _reference_key(world: World, label: dict[int, int]) -> bytes:
    """The state in the reference encoding (every field through ``fingerprint.encode``)."""
    order = sorted(world.agents, key=lambda a: label[a.unique_id])
    agents = tuple(
        tuple(
            tuple(sorted(label[u] for u in getattr(a, k)))
            if k in ("lost_to", "dead")
            else fingerprint.encode(getattr(a, k), label)
            for k in world.fields
        )
        for a in order
    )
    links = sorted(
        (label[s] if s >= 0 else -1, label[r], tuple(fingerprint.encode(m, label) for m in q))
        for (s, r), q in world.network.links.items()
    )
    return fingerprint.digest((agents, links, world.next_group))


@pytest.mark.parametrize(
    "case",
    [
        pattern_case(Formation.WEDGE, 2, ("leader", "R1")),
        pattern_case(Formation.COLUMN, 2, ("leader",), Formation.LINE),
    ],
    ids=lambda c: c.name(),
)
def test_the_fast_fingerprint_merges_what_the_reference_encoding_merges(case):
    """On every reachable state: two states share the fast hash iff they share the reference
    encoding's (so the fast path drops nothing and adds nothing)."""
    world = World(case)
    frontier, pairs = [world.save()], set()
    seen = {world.key()}
    while frontier:
        assert len(seen) <= SMALL_MAX_STATES
        world.restore(frontier.pop())
        state = world.save()
        for t in world.enabled():
            world.restore(state)
            world.apply(t)
            key, label = world.labelled_key()
            pairs.add((key, _reference_key(world, label)))
            if key not in seen:
                seen.add(key)
                frontier.append(world.save())
    fast, reference = {p[0] for p in pairs}, {p[1] for p in pairs}
    assert len(fast) == len(reference) == len(pairs) > 20
