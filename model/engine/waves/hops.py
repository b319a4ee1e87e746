"""The delivery time of each hop of an applied wave, exactly as the network's additions give it."""

from __future__ import annotations

import numpy as np

from model.engine.clock import exact_sums


class HopClock:
    """The delivery time after k hops from t0, as the network's float additions give it."""

    def __init__(self, t0: float, latency: float, hops: int) -> None:
        self.t0, self.latency = t0, latency
        self._times: np.ndarray | None = None
        if not exact_sums(t0, latency, hops):
            steps = np.full(hops + 1, latency)
            steps[0] = t0
            self._times = np.add.accumulate(steps)  # sequential, like t = t + latency

    def at(self, k: int) -> float:
        """The time of hop k."""
        if self._times is None:
            return self.t0 + k * self.latency
        return float(self._times[k])
