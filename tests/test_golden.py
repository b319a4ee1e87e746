"""The message path is an optimisation only: every recorded run must come out bit for bit the same.

The record (tests/golden/golden.json, made by `tests/golden_cases.py --record` before the message
path was changed) holds each run's snapshots, message tallies by signal and by cause, the rows
fired, the data collected, the step count and, for one run, the full message trace.
"""

from __future__ import annotations

import json

import pytest

from tests.golden_cases import GOLDEN, cases, record

RECORDED = json.loads(GOLDEN.read_text())


def test_the_record_covers_every_case():
    assert sorted(RECORDED) == sorted(cases())


@pytest.mark.parametrize("name", sorted(cases()))
def test_run_matches_the_golden_record(name):
    got = record(cases()[name])
    want = RECORDED[name]
    for key in want:
        assert got[key] == want[key], f"{name}: {key} differs from the golden record"
