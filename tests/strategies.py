"""The tests' Hypothesis strategies (``from strategies import``), in one place.

- ``engine_runs``: keyword scenarios (``n_agents``, arrival policy, timing, latency, spacing,
  switch orders) for comparing an engine with the per-message one (test_compiled, test_waves).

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
