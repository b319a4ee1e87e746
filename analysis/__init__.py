"""Analysis of sweep results: tidy frames, growth fits, the report and its verdict."""

from analysis.fits import compare_laws, power_law, straight_line
from analysis.load import Results, load
from analysis.rule import at_most_linear, classify

__all__ = [
    "Results",
    "at_most_linear",
    "classify",
    "compare_laws",
    "load",
    "power_law",
    "straight_line",
]
