"""Valid input at the edges (issue 13.2-13.3): a formation may travel as far as the run lasts,
and the invariants work in units of the spacing, at any spacing the model accepts, and never
pass on a position that is not a number."""

from __future__ import annotations

import json
import math

import pytest
from helpers import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from model import FormationModel, invariants

FAR = {
    "formation": "line",
    "formation_velocity": 1.0,
    "spacing": 0.001,
    "events": [{"t": 999, "arrive": "leader"}],
}


def test_a_formation_that_drives_past_a_million_spacings_keeps_running():
    snap = FormationModel(**FAR).run_to_rest()
    assert snap["at_rest"] and invariants.violations(snap) == []
    leader = next(a for a in snap["agents"] if a["role"] == "leader")
    assert leader["pos"][1] == pytest.approx(snap["time"])  # it went fv * t up the heading
    assert leader["pos"][1] > 1e6 * snap["spacing"]  # past where the space used to end


def test_the_far_travelling_scenario_runs_from_the_command_line(tmp_path):
    scenario = tmp_path / "far.json"
    scenario.write_text(json.dumps(FAR))
    done = run_cli("run", "--scenario", scenario, "--json")
    assert done.returncode == 0, done.stderr
    snap = json.loads(done.stdout)
    assert snap["at_rest"] and len(snap["agents"]) == 2


@settings(max_examples=30, deadline=None)
@given(
    spacing=st.sampled_from([1e-100, 1e-30, 1e-7, 1e-3, 1.0, 1e7, 1e30, 1e100]),
    fv=st.sampled_from([0.0, 1.0, 1e3]),
    formation=st.sampled_from(["line", "wedge", "column"]),
    n=st.integers(1, 9),
    seed=st.integers(0, 2**16),
)
def test_the_invariants_hold_in_units_of_the_spacing_at_any_accepted_spacing(
    spacing, fv, formation, n, seed
):
    model = FormationModel(
        n_agents=n,
        formation=formation,
        spacing=spacing,
        formation_velocity=fv,
        arrival_interval=3.0,
        switches=[f"{'wedge' if formation != 'wedge' else 'line'}@20"],
        failures=1 if n > 2 else 0,
        rng=seed,
    )
    snap = model.run_to_rest()
    json.loads(json.dumps(snap, allow_nan=False))  # finite numbers: valid JSON
    problems = invariants.violations(snap)
    far = invariants.resolution(snap) > invariants.COARSEST
    if far:  # a spacing of 1e-100 driven 1e-3 world units: floats cannot show the slots
        assert problems and all("resolve slots only" in p for p in problems), problems
        return
    assert snap["at_rest"] and problems == []
    assert all(h["valid"] for h in snap["heals"])


def test_one_arrival_at_a_tiny_spacing_shares_no_slot():
    snap = FormationModel(
        formation="line", spacing=1e-7, events=[{"t": 0, "arrive": "leader"}]
    ).run_to_rest()
    assert invariants.violations(snap) == []


def test_a_heal_at_a_tiny_spacing_is_valid():
    snap = FormationModel(n_agents=6, spacing=1e-7, failures=1, rng=3).run_to_rest()
    assert snap["heals"] and all(h["valid"] for h in snap["heals"])


@pytest.mark.parametrize("spacing", [1e308, 1e101, 1e-101, 5e-324])
def test_a_spacing_floats_cannot_hold_is_a_one_line_error(spacing):
    with pytest.raises(ValueError) as info:
        FormationModel(formation="line", spacing=spacing, n_agents=3)
    text = str(info.value)
    assert "\n" not in text and "spacing" in text and repr(spacing) in text and "1e+100" in text


def test_a_formation_velocity_floats_cannot_hold_is_a_one_line_error():
    with pytest.raises(ValueError, match=r"formation_velocity 1e\+200: expected at most 1e\+100"):
        FormationModel(formation_velocity=1e200)


def _snapshot_with(pos: list[float]) -> dict:
    snap = FormationModel(
        formation="line", events=[{"t": 0, "arrive": "leader"}, {"t": 0, "arrive": "leader"}]
    ).run_to_rest()
    assert invariants.violations(snap) == []
    snap["agents"][1]["pos"] = pos
    return snap


@pytest.mark.parametrize(
    "pos", [[math.nan, 0.0], [0.0, math.inf], [-math.inf, math.nan]], ids=["nan", "inf", "both"]
)
def test_a_position_that_is_not_a_number_never_passes(pos):
    problems = invariants.violations(_snapshot_with(pos))
    assert any("no finite position" in p for p in problems), problems


def test_two_members_on_one_slot_are_found_in_units_of_the_spacing():
    snap = FormationModel(
        formation="line",
        spacing=1e-7,
        events=[{"t": 0, "arrive": "leader"}, {"t": 0, "arrive": "leader"}],
    ).run_to_rest()
    snap["agents"][1]["pos"] = list(snap["agents"][0]["pos"])
    problems = invariants.violations(snap)
    first, second = snap["agents"][0]["id"], snap["agents"][1]["id"]
    assert any(f"agents {first} and {second} share a slot" in p for p in problems), problems
