"""Float arithmetic of the clock: sums of hops and of unit steps, exactly as a loop would add them.

The model's times are float sums (``t = t + latency`` per hop, ``t = t + 1`` per step tick).
Skipping many of them at once must give the very float the loop would have reached, so that a
run stays bit for bit the same whether its idle ticks run or are skipped.
"""

from __future__ import annotations

import math
from fractions import Fraction

#: The clock counts whole time units exactly only below 2^53; the model keeps well inside.
CLOCK_LIMIT = 2.0**52
#: The longest latency, interval, period or timeout: a run of 10^3 hops of it stays inside.
DURATION_LIMIT = 1e12


def check_clock(value: float, where: str, limit: float = DURATION_LIMIT) -> float:
    """A time or duration the clock can count in whole units, or a one-line ValueError."""
    if value > limit:
        raise ValueError(
            f"{where} {value!r}: expected at most {limit:g} (the clock counts time units in "
            "floats, exactly only below 2^52)"
        )
    return value


def _dyadic_denominator(value: float) -> int | None:
    """The denominator of a float if it is a power of two (always, for finite floats)."""
    den = Fraction(value).denominator
    return den if not den & (den - 1) else None


_LATENCY_DENOMINATOR: dict[float, int | None] = {}


def exact_sums(t0: float, latency: float, hops: int) -> bool:
    """True when every partial sum t0 + k*latency is a float, so no addition rounds."""
    den = _LATENCY_DENOMINATOR.get(latency)
    if den is None:
        den = _LATENCY_DENOMINATOR.setdefault(latency, _dyadic_denominator(latency) or 0)
    if not den:
        return False
    scaled = t0 * den  # exact: den is a power of two
    if not scaled.is_integer():
        start = _dyadic_denominator(t0)
        if start is None:
            return False
        den = max(den, start)
        scaled = t0 * den
    return scaled + hops * (latency * den) < 2**53


def add_ones(x: float, k: int) -> float:
    """``x`` after ``k`` times ``x = x + 1.0``, in O(log x) additions (0 <= x < 2^53).

    Within a binade [2^(e-1), 2^e) below 2^53 every x is a multiple of its ulp (at most 1), so
    adding whole units is exact until 2^e; only the addition that crosses into the next binade
    rounds, and it is done one at a time, as the loop does it.
    """
    while k > 0:
        if x < 1.0:
            x += 1.0
            k -= 1
            continue
        _, e = math.frexp(x)
        if e > 53:
            raise OverflowError(f"clock {x!r}: past 2^53 a time unit no longer changes it")
        room = math.floor(math.ldexp(1.0, e) - x)  # (exact: Sterbenz)
        if room >= 1:
            step = min(k, room)
            x += step
            k -= step
        else:
            x += 1.0
            k -= 1
    return x


def ticks_before(x: float, limit: float, until: float) -> tuple[int, float]:
    """How many unit ticks from ``x`` on fall before ``limit`` and at or before ``until``.

    Returns that count k and the first tick after them, ``add_ones(x, k)``.
    """

    def inside(t: float) -> bool:
        return t < limit and t <= until

    if not inside(x):
        return 0, x
    k = max(1, math.ceil(min(limit, until) - x))  # (until is finite)
    t = add_ones(x, k)
    while k > 1 and not inside(add_ones(x, k - 1)):
        k -= 1
        t = add_ones(x, k)
    while inside(t):
        k += 1
        t = add_ones(x, k)
    return k, t


def first_at_or_after(x: float, target: float) -> tuple[int, float]:
    """The least k with ``add_ones(x, k) >= target``, and that value."""
    if x >= target:
        return 0, x
    k = max(1, math.ceil(target - x))
    t = add_ones(x, k)
    while k > 1 and add_ones(x, k - 1) >= target:
        k -= 1
        t = add_ones(x, k)
    while t < target:
        k += 1
        t = add_ones(x, k)
    return k, t


def instants_at_or_before(t: float, period: float) -> int:
    """The index k of the last instant ``k * period`` (as a float product) at or before ``t``.

    ``floor(t / period)`` alone is off by one where the division rounds: 66.9 / 0.3 gives
    222.99999999999997 although 223 * 0.3 is 66.9. The product is the instant the model
    schedules, so the index is corrected against it.
    """
    k = math.floor(t / period)
    while k * period > t:
        k -= 1
    while (k + 1) * period <= t:
        k += 1
    return k


def next_instant(t: float, period: float) -> float:
    """The first instant ``k * period`` strictly after ``t`` (``period > 0``)."""
    return (instants_at_or_before(t, period) + 1) * period


def last_instant(t: float, period: float) -> float:
    """The last instant ``k * period`` at or before ``t``."""
    return instants_at_or_before(t, period) * period
