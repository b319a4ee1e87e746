"""The one rule that names a growth from its exponent, used by every table, the verdict and the
notebooks."""

from __future__ import annotations

#: How far an exponent may lie from 0, 1 or 2 and still be called constant, linear or quadratic.
TOLERANCE = 0.1
#: The growth classes, slowest first.
CLASSES = (
    "decreasing",
    "constant",
    "sub-linear",
    "linear",
    "super-linear",
    "quadratic",
    "faster than quadratic",
)
#: Growth classes that satisfy the thesis's claim, read as "at most linear".
AT_MOST_LINEAR = CLASSES[:4]
#: The rule in words, as the report states it.
RULE = (
    "A growth is named from k, the slope of log y against log n over the largest sizes: "
    f"constant, linear or quadratic when k lies within {TOLERANCE:g} of 0, 1 or 2; sub-linear "
    f"between them ({TOLERANCE:g} < k < {1 - TOLERANCE:g}), super-linear "
    f"({1 + TOLERANCE:g} < k < {2 - TOLERANCE:g}), faster than quadratic above "
    f"{2 + TOLERANCE:g}, decreasing below -{TOLERANCE:g}. Where a closed form matches every "
    "run (the balance counts of one-sided and alternating arrivals), the growth is that of its "
    "leading term, whatever a fit over a few sizes says. The thesis's claim of linear "
    "complexity is read as at most linear: constant, sub-linear and linear growth satisfy it, "
    "super-linear and quadratic growth do not."
)


def classify(exponent: float) -> str:
    """The name of the growth n^exponent under the rule."""
    for k, name in ((0.0, "constant"), (1.0, "linear"), (2.0, "quadratic")):
        if abs(exponent - k) <= TOLERANCE + 1e-9:
            return name
    if exponent < 0.0:
        return "decreasing"
    if exponent < 1.0:
        return "sub-linear"
    if exponent < 2.0:
        return "super-linear"
    return "faster than quadratic"


def slowest(classes) -> str:
    """The slowest of some growth classes."""
    return min(classes, key=CLASSES.index)


def fastest(classes) -> str:
    """The fastest of some growth classes (the worst case)."""
    return max(classes, key=CLASSES.index)


def at_most_linear(growth: str) -> bool:
    """Whether a growth class satisfies 'at most linear'."""
    return growth in AT_MOST_LINEAR
