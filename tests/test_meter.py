"""One meter for every method (issue 31, model/protocol/baselines/meter.py): messages point to
point, transmissions, receptions, slot changes and travel of placed members, busiest agents."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model import FormationModel
from model.protocol.baselines.meter import COLUMNS, Meter

PROFILE = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PROTOCOLS = ("thesis", "assigned", "friends", "templates")


def metered(**kwargs) -> tuple[FormationModel, dict, dict, dict]:
    model = FormationModel(**kwargs)
    meter = Meter(model)
    first: dict[int, tuple[float, float]] = {}  # where each newcomer was placed
    model.ledger.on_join.append(lambda a: first.setdefault(a.unique_id, tuple(a.offset)))
    snap = model.run_to_rest()
    return model, snap, meter.columns(), first


@PROFILE
@given(
    st.sampled_from(PROTOCOLS),
    st.integers(1, 30),
    st.sampled_from(["wedge", "line", "column"]),
    st.booleans(),
    st.sampled_from(["random", "leader", "right_end", "alternate_ends"]),
    st.integers(0, 2**16),
)
def test_every_method_is_charged_by_the_same_meter(protocol, n, shape, sequential, policy, seed):
    model, snap, cols, first = metered(
        n_agents=n, formation=shape, sequential=sequential, arrival_interval=1.0,
        arrival=policy, protocol=protocol, rng=seed,
    )  # fmt: skip
    assert snap["at_rest"]
    total = snap["metrics"]["messages_total"]
    # point to point, every message is one; a broadcast's receivers are receptions
    assert cols["messages_p2p"] == cols["receptions"] == total
    assert cols["max_receptions_per_agent"] == snap["metrics"]["max_messages_per_agent"]
    assert cols["transmissions"] <= cols["messages_p2p"]
    if protocol != "friends":  # nothing else broadcasts
        assert cols["transmissions"] == total
    if protocol != "thesis":  # the baselines' own count of slot changes agrees
        assert cols["slot_changes"] == model.controller.moves
    # every placed member that ended off the slot it was placed on moved at least that far
    ends = {a.unique_id: tuple(a.offset) for a in model.members if a.unique_id in first}
    moved = [math.dist(first[uid], end) for uid, end in ends.items()]
    assert cols["slot_changes"] >= sum(d > 1e-9 for d in moved)
    assert cols["travel"] >= sum(moved) - 1e-6
    assert cols["max_slot_changes_per_agent"] <= cols["slot_changes"]
    assert cols["max_travel_per_agent"] <= cols["travel"] + 1e-9


@settings(max_examples=10, deadline=None)
@given(st.integers(2, 40), st.integers(0, 2**16))
def test_friends_joins_are_one_broadcast_and_one_answer_from_each_agent_present(n, seed):
    _, _, cols, _ = metered(
        n_agents=n, sequential=True, arrival_interval=1.0, protocol="friends", rng=seed
    )
    joins = range(1, n)  # the k-th newcomer finds k agents present
    assert cols["transmissions"] == sum(1 + k for k in joins)
    assert cols["receptions"] == sum(2 * k for k in joins)
    assert cols["max_transmissions_per_agent"] == n - 1  # an answer to each later newcomer


def test_the_thesis_moves_of_placed_members_are_counted():
    # issue 31: they were "not counted"; a wedge's joins shift placed members along their side
    _, _, cols, _ = metered(n_agents=16, sequential=True, arrival_interval=1.0, rng=1)
    assert cols["slot_changes"] > 0 and cols["travel"] >= cols["slot_changes"]


def test_the_wave_engine_is_not_metered():
    model = FormationModel(n_agents=8, engine="waves", sequential=True, arrival_interval=1.0)
    meter = Meter(model)
    model.run_to_rest()
    assert all(math.isnan(v) for v in meter.columns().values())
    assert set(meter.columns()) == set(COLUMNS)
