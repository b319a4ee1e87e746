"""The kernel's random latencies, drawn ahead in Python from a twin of the model's generator.

Passing a numpy ``Generator`` into a numba function costs 7 to 12 µs per call (its unboxing goes
through ctypes), more than a whole delivery instant. So the kernel reads its latency draws from
a float array instead, in the order it sends: ``rng.random()`` values for the uniform model,
``rng.exponential(latency)`` values for the exponential one (numpy draws an array element by
element as it draws scalars, so the values are the same). A twin generator, set to the model
generator's state, fills the array ahead; after each call the model's own generator draws
(and drops) as many values as the kernel used, so its stream and its state are the ones the
per-message engine leaves. When something else drew from the model's generator between two
calls (an arrival's spot, a random member), its state no longer is the one the twin expects,
and the twin is set to it again. With constant latency nothing is drawn and the array is empty.
"""

from __future__ import annotations

import numpy as np

#: Draws taken ahead at once, at least (the kernel wants ``DRAW_MARGIN`` unused, plus 16 for
#: each message the receiver keeps, before each delivery, and asks for more at that safe point).
CHUNK = 512


class LatencyDraws:
    """The latency draws one model's kernel reads, kept in step with the model's generator."""

    def __init__(self, rng: np.random.Generator, latency_code: int, latency: float) -> None:
        self.rng = rng  # (the network sets it to the model's at every call: it may be replaced)
        self.code = latency_code  # 0 constant (no draws), 1 uniform, 2 exponential
        self.latency = latency
        self.values = np.zeros(0)  # the draws ahead: values[used:] are not used yet
        self.used = 0
        self._twin: np.random.Generator | None = None
        self._expected: dict | None = None  # the model generator's state the twin follows

    def _draw(self, rng: np.random.Generator, k: int) -> np.ndarray:
        """The next k values of a generator, as the per-message engine draws them."""
        return rng.random(k) if self.code == 1 else rng.exponential(self.latency, k)

    def before(self, need: int) -> np.ndarray:
        """The draws for the next call, at least ``need`` of them unused (index: ``used``)."""
        if self.code == 0:
            return self.values
        state = self.rng.bit_generator.state
        if self._twin is None or state != self._expected:  # (first call, or drawn from since)
            kind = type(self.rng.bit_generator)
            if self._twin is None or type(self._twin.bit_generator) is not kind:
                self._twin = np.random.Generator(kind())
            self._twin.bit_generator.state = state
            self._expected = state
            self.values, self.used = self._draw(self._twin, max(CHUNK, need)), 0
        elif len(self.values) - self.used < need:
            more = self._draw(self._twin, max(CHUNK, need))
            self.values, self.used = np.concatenate([self.values[self.used :], more]), 0
        return self.values

    def after(self, used: int) -> None:
        """The call used draws up to ``used``: the model's generator takes as many."""
        if self.code == 0 or used == self.used:
            return
        self._draw(self.rng, used - self.used)
        self.used = used
        self._expected = self.rng.bit_generator.state
