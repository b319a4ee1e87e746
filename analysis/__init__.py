"""Analysis of sweep results: tidy frames, growth fits, the report and its verdict."""

from analysis.fits import growth_class, linear_or_quadratic, power_law, straight_line
from analysis.load import Results, load

__all__ = ["Results", "growth_class", "linear_or_quadratic", "load", "power_law", "straight_line"]
