"""No run on valid input hangs: beacon instants always move forward, and the event loop stops a
run that is stuck at one instant (a StuckError naming it) or past its wall-clock limit."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time

import pytest
from helpers import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

from model import FormationModel
from model.engine.clock import instants_at_or_before, last_instant, next_instant
from model.engine.eventloop import StuckError

#: Issue 24's reproducer: beacon_period 0.3, where (floor(66.9 / 0.3) + 1) * 0.3 is 66.9 again.
PERIOD_03 = {
    "formation": "wedge",
    "beacon_period": 0.3,
    "beacon_timeout": 0.33,
    "events": [
        {"t": 33, "arrive": "left_end"},
        {"t": 36, "leave": "random"},
        {"t": 63, "arrive": "left_end"},
        {"t": 63, "arrive": "right_end"},
        {"t": 63, "arrive": "left_end"},
        {"t": 66, "leave": "random"},
    ],
}


def run_isolated(code: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """Run code in a fresh interpreter, so that a regression fails here instead of hanging."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


periods = st.floats(0.05, 5.0).map(lambda p: round(p, 3)) | st.floats(0.05, 5.0)
times = st.floats(0.0, 1e6)


@settings(max_examples=300, deadline=None)
@given(t=times, period=periods)
def test_the_next_beacon_instant_is_always_after_now_and_the_last_at_or_before(t, period):
    k = instants_at_or_before(t, period)
    assert k * period <= t < (k + 1) * period
    assert last_instant(t, period) <= t < next_instant(t, period)


@settings(max_examples=200, deadline=None)
@given(k=st.integers(0, 10**6), period=periods)
def test_at_a_beacon_instant_the_next_one_is_one_period_on(k, period):
    at = k * period  # (the instant the model schedules: the product, not a sum)
    assert instants_at_or_before(at, period) == k
    assert next_instant(at, period) == (k + 1) * period


def test_the_instant_that_rounded_back_to_itself():
    t = 31 * 0.3  # a beacon instant as the model schedules it
    assert (math.floor(t / 0.3) + 1) * 0.3 == t  # the old next instant: the same one again
    assert next_instant(t, 0.3) == 32 * 0.3 > t


def test_a_beacon_period_not_exact_in_binary_comes_to_rest():
    result = run_isolated(
        f"""
        from model import FormationModel, invariants
        snap = FormationModel.from_scenario({PERIOD_03!r}, rng=47010).run_to_rest(time_limit=30)
        assert snap["at_rest"] and not invariants.violations(snap), snap.get("not_at_rest")
        print("rest", snap["metrics"]["time_to_rest"])
        """
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.startswith("rest")


def test_the_cli_runs_that_scenario_to_the_end(tmp_path):
    import json

    path = tmp_path / "period.json"
    path.write_text(json.dumps(PERIOD_03), encoding="utf-8")
    result = subprocess.run(
        [sys.executable, "-m", "model", "run", "--scenario", str(path), "--seed", "47010"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]


class Again:
    """A callback that schedules itself at the same instant, for ever: a livelock."""

    def __init__(self, model: FormationModel) -> None:
        self.model = model
        self.calls = 0

    def again(self) -> None:
        self.calls += 1
        self.model.schedule_event(self.again, at=self.model.time)


def stuck_model() -> tuple[FormationModel, Again]:
    model = FormationModel(n_agents=3, rng=0)
    loop = Again(model)
    model.schedule_event(loop.again, at=5.0)
    return model, loop


def test_a_run_stuck_at_one_instant_raises_naming_it():
    model, loop = stuck_model()
    with pytest.raises(StuckError, match=r"stuck at model time 5\.0: .*Again\.again"):
        model.run_to_rest()
    assert loop.calls > 0 and model.time == 5.0


def test_run_for_stops_a_livelock_too():
    model, _ = stuck_model()
    with pytest.raises(StuckError, match=r"stuck at model time 5\.0"):
        model.run_for(10)


def test_time_limit_stops_a_run_inside_one_instant():
    model, _ = stuck_model()
    start = time.perf_counter()
    with pytest.raises(TimeoutError, match=r"time limit 0\.2 s"):
        model.run_to_rest(time_limit=0.2)
    assert time.perf_counter() - start < 5.0  # (the deadline is checked inside the instant)


def test_many_arrivals_at_one_instant_are_not_taken_for_a_livelock():
    snap = FormationModel(n_agents=300, arrival_interval=0.0, rng=1).run_to_rest()
    assert snap["at_rest"] and snap["metrics"]["joins"] == 299
