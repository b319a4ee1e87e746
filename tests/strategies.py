"""The tests' Hypothesis strategies (``from strategies import``), in one place.

- ``engine_runs``: keyword scenarios (``n_agents``, arrival policy, timing, latency, spacing,
  switch orders) for comparing an engine with the per-message one (test_compiled, test_waves).
- ``scripts``: scripted scenarios (``events``): arrivals at any member and time, switches
  among them and at any time, and optionally failures, leaves and message loss
  (test_properties, test_failures, test_faults_anytime).

Each draws the union of what the copies it replaced drew; a parameter stands only for a bound
a test sets (how many arrivals or faults, how often a large run, what an engine refuses).
Plain helpers (the seed-driven ``random_events`` among them) are in ``helpers.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hypothesis import strategies as st

from model import ARRIVAL_POLICIES, FORMATIONS

LATENCY_MODELS = ("constant", "uniform", "exponential")

#: The gaps between scripted arrivals: the values the scripted copies sampled (zeros twice:
#: arrivals at one instant) and any real gap up to 6 (test_faults_anytime's).
GAPS = st.one_of(
    st.sampled_from([0.0, 0.0, 0.25, 0.5, 1.0, 2.0, 3.5, 7.0, 10.0, 30.0, 40.0]),
    st.floats(0, 6, allow_nan=False),
)
#: Any member a scripted arrival or departure names: by kind, or by side and index.
SELECTOR = st.one_of(
    st.sampled_from(["leader", "left_end", "right_end", "random"]),
    st.fixed_dictionaries(
        {"side": st.sampled_from(["left", "right"]), "index": st.integers(0, 12)}
    ),
)
#: The message-loss rates the fault tests drew (test_failures' and test_faults_anytime's).
FAULT_LOSSES = (0.0, 0.01, 0.05, 0.1)


@st.composite
def engine_runs(
    draw: st.DrawFn,
    *,
    large_one_in: int = 15,
    sequential_share: tuple[int, int] = (1, 3),
    switches_one_in: int = 3,
    latency_models: Sequence[str] = LATENCY_MODELS,
) -> dict[str, Any]:
    """Bursts, all at once, spread and one at a time; switches during joins and after; n up
    to 40, and one run in ``large_one_in`` of 250 to 300 (sequential, no switches).

    ``sequential_share`` (k, m): k runs in m are sequential; ``switches_one_in``: one small run
    in so many gets one or two switch orders. ``latency_models``: the wave engine refuses the
    random ones (its bulk joins assume one hop per latency), so test_waves passes
    ``("constant",)``.
    """
    large = draw(st.integers(0, large_one_in - 1)) == 0
    n = draw(st.integers(250, 300)) if large else draw(st.integers(1, 40))
    share, of = sequential_share
    params: dict[str, Any] = {
        "n_agents": n,
        "formation": draw(st.sampled_from(FORMATIONS)),
        "arrival": draw(st.sampled_from(ARRIVAL_POLICIES)),
        "sequential": large or draw(st.integers(0, of - 1)) < share,
        "arrival_interval": draw(st.sampled_from([0.0, 0.3, 0.5, 1.0, 3.0, 7.3, 40.0])),
        "latency": draw(st.sampled_from([1.0, 0.25, 0.3, 0.7, 2.0])),
        "latency_model": draw(st.sampled_from(latency_models)),
        "spacing": draw(st.sampled_from([1.0, 0.37, 2.5])),
        "rng": draw(st.integers(0, 2**16)),
    }
    if not large and draw(st.integers(0, switches_one_in - 1)) == 0:
        targets = [f for f in FORMATIONS if f != params["formation"]]
        first = draw(st.sampled_from(targets))
        times = sorted(draw(st.lists(st.integers(0, 300), min_size=1, max_size=2)))
        orders = [f"{first}@{times[0]}"]
        if len(times) > 1 and times[1] > times[0]:
            orders.append(
                f"{draw(st.sampled_from([f for f in FORMATIONS if f != first]))}@{times[1]}"
            )
        params["switches"] = orders
    return params


@st.composite
def scripts(
    draw: st.DrawFn,
    *,
    arrivals: tuple[int, int] = (0, 60),
    departures: tuple[int, int | None] = (0, 0),
    losses: Sequence[float] = (0.0,),
) -> dict[str, Any]:
    """A formation, its events and its latency: ``arrivals`` (min, max) arrivals at any member
    (``GAPS`` apart, so some at equal times), a switch before one arrival in ten, up to two
    more switches at any time, ``departures`` (min, max; None: as many as the arrivals)
    failures and leaves of any member at any time, every latency model, ``losses``.

    The events are sorted by time, a switch before the other events of its instant; each
    switch orders a shape other than the one before it (in that order).
    """
    formation = draw(st.sampled_from(FORMATIONS))
    n = draw(st.integers(*arrivals))
    events: list[dict[str, Any]] = []
    t = 0.0
    for _ in range(n):
        t += draw(GAPS)
        if draw(st.integers(0, 9)) == 0:
            events.append({"t": t, "switch": None})
        events.append({"t": t, "arrive": draw(SELECTOR)})
    low, high = departures
    high = n if high is None else min(high, n)
    if high > 0:
        departure = st.tuples(
            st.sampled_from(["fail", "fail", "leave"]),
            SELECTOR,
            st.floats(0, max(120.0, t + 30), allow_nan=False),
        )
        for kind, who, at in draw(st.lists(departure, min_size=min(low, high), max_size=high)):
            events.append({"t": at, kind: who})
    for at in draw(st.lists(st.floats(0, max(150.0, t + 30), allow_nan=False), max_size=2)):
        events.append({"t": at, "switch": None})
    events.sort(key=lambda e: (e["t"], "switch" not in e))
    current = formation
    for event in events:
        if "switch" in event:
            current = draw(st.sampled_from([f for f in FORMATIONS if f != current]))
            event["switch"] = current
    scenario: dict[str, Any] = {
        "formation": formation,
        "events": events,
        "latency": draw(st.sampled_from([0.5, 1.0, 2.0])),
        "latency_model": draw(st.sampled_from(LATENCY_MODELS)),
    }
    if any(losses):
        scenario["loss"] = draw(st.sampled_from(losses))
    return scenario
