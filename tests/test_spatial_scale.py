"""The spatial scenario's n-scaled defaults (docs/protocol.md section 10, "At scale (issue 25)").

Beyond 11 agents the workspace and the beacon range grow as √(n/11) and the formation is
anchored after each balance; up to 11 agents the thesis's values hold; a value given always
wins; and the thesis's rule at n = 100 still strands agents and says so.
"""

from __future__ import annotations

import math

import pytest

from model import FormationModel
from model.modes.spatial import THESIS_BEACON_RANGE, THESIS_WORKSPACE


def spatial(n: int, **keywords: object) -> FormationModel:
    """A spatial wedge of n agents, seed 0, with only the keywords given."""
    return FormationModel(n_agents=n, mode="spatial", formation="wedge", rng=0, **keywords)


def test_a_wedge_of_100_given_only_n_mode_formation_and_seed_assembles_at_rest():
    model = spatial(100)
    snap = model.run_to_rest()
    assert snap["at_rest"], snap.get("not_at_rest")
    assert len(model.members) == 100, "every agent joined"
    assert all(a["role"] != "free" for a in snap["agents"])
    assert snap["metrics"]["out_of_range"] == 0


@pytest.mark.parametrize("n", [1, 2, 7, 11])
def test_up_to_11_agents_the_thesis_values_hold(n):
    p = spatial(n).spatial.p
    assert (p.workspace, p.beacon_range, p.drift) == (20.0, 30.0, "thesis")


@pytest.mark.parametrize("n", [12, 100, 1000])
def test_beyond_11_agents_the_ranges_grow_as_the_root_of_n_over_11_and_the_drift_is_anchored(n):
    p = spatial(n).spatial.p
    grow = math.sqrt(n / 11)
    assert p.workspace == pytest.approx(THESIS_WORKSPACE * grow)
    assert p.beacon_range == pytest.approx(THESIS_BEACON_RANGE * grow)
    assert p.drift == "anchored"


@pytest.mark.parametrize(
    ("keyword", "value"),
    [("workspace", 25.0), ("beacon_range", 41.0), ("drift", "thesis"), ("workspace", 20.0)],
)
def test_a_value_the_user_gives_wins_over_the_n_scaled_default(keyword, value):
    p = spatial(100, **{keyword: value}).spatial.p
    assert getattr(p, keyword) == value
    others = {"workspace", "beacon_range", "drift"} - {keyword}
    defaults = spatial(100).spatial.p
    assert all(getattr(p, k) == getattr(defaults, k) for k in others), "the others keep theirs"


def test_a_value_given_wins_at_small_n_too():
    p = spatial(7, workspace=40.0, beacon_range=12.0, drift="anchored").spatial.p
    assert (p.workspace, p.beacon_range, p.drift) == (40.0, 12.0, "anchored")


def test_the_thesis_rule_at_100_agents_strands_searchers_and_says_so():
    model = spatial(100, workspace=20.0, beacon_range=30.0, drift="thesis")
    snap = model.run_to_rest()
    assert not snap["at_rest"]
    assert snap["not_at_rest"].startswith("out_of_range"), snap["not_at_rest"]
    stranded = snap["metrics"]["out_of_range"]
    assert stranded > 0
    assert len(model.members) == 100 - stranded, "the stranded agents never joined"
