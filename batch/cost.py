"""The expected cost of a run, from its parameters alone: the order of a sweep and its ETA."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: A run's fixed cost (building the model, storing its rows) in the units of n_agents².
#: Measured on 1,080 runs of the default sweep's grid: about 0.7 ms a run plus 7 µs times n².
RUN_OVERHEAD = 100


def expected_cost(params: Mapping[str, Any]) -> int:
    """n² plus a fixed overhead: each join into m members costs about m messages."""
    n = int(params["n_agents"])
    return n * n + RUN_OVERHEAD
