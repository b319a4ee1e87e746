"""`python -m model rules --source LABEL` prints the code generated from a row, and only that."""

from __future__ import annotations

import subprocess
import sys

import pytest
from helpers import ROOT, run_cli

from model.io.cli import main
from model.protocol.rules import TABLE


@pytest.mark.parametrize("label", ["j", "x25", "a4"])
def test_the_printed_code_is_the_rows_actions_updates_and_sends_in_order(label, capsys):
    assert main(["rules", "--source", label]) == 0
    code = capsys.readouterr().out
    rows = [rule for rule in TABLE if rule.label == label]
    assert code.count("def fire(controller, agent, msg):") == len(rows)
    rule = rows[0]
    calls = [line.split("#")[1].strip() for line in code.splitlines() if "(ctx)  #" in line]
    assert calls == list(rule.actions)
    assert code.count("send(Message(") + code.count("controller._emit(") == len(rule.outputs)
    assert code.count("agent.") >= len(rule.updates)
    for name in rule.updates:
        assert f"agent.{name} = " in code


def test_a_label_that_appears_twice_prints_both_rows(capsys):
    assert main(["rules", "--source", "q"]) == 0
    out = capsys.readouterr().out
    assert out.count("def fire(") == sum(1 for r in TABLE if r.label == "q") == 2


def test_an_unknown_label_is_one_line_naming_it_and_the_labels():
    result = run_cli("rules", "--source", "zz")
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "'zz'" in lines[0] and "x1, x2" in lines[0]


def test_a_reader_that_goes_away_is_not_an_error():
    command = f"set -o pipefail; {sys.executable} -m model rules | true"
    result = subprocess.run(
        ["bash", "-c", command], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0
    assert result.stderr == ""
