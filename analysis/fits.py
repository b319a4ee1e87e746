"""Growth fits: power laws on log-log axes and straight lines, bootstrap intervals over seeds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BOOTSTRAP = 500
LEVEL = 0.95


@dataclass(frozen=True)
class PowerFit:
    """y ≈ prefactor · n^exponent, fitted by least squares on log-log axes."""

    exponent: float
    prefactor: float
    low: float  # the exponent's bootstrap interval
    high: float
    r2: float
    points: int

    @property
    def growth(self) -> str:
        """The growth class the interval supports."""
        return growth_class(self.exponent, self.low, self.high)

    def describe(self) -> str:
        """'n^1.99 [1.98, 2.00]'."""
        return f"n^{self.exponent:.2f} [{self.low:.2f}, {self.high:.2f}]"


@dataclass(frozen=True)
class LinearFit:
    """y ≈ intercept + slope · x."""

    slope: float
    intercept: float
    slope_low: float
    slope_high: float
    intercept_low: float
    intercept_high: float
    r2: float
    points: int


@dataclass(frozen=True)
class ModelChoice:
    """Linear against quadratic in n, by Akaike's criterion on the same points."""

    aic_linear: float
    aic_quadratic: float
    quadratic_coefficient: float

    @property
    def better(self) -> str:
        """'linear' or 'quadratic': the lower AIC (a difference under 2 favours linear)."""
        return "quadratic" if self.aic_quadratic < self.aic_linear - 2.0 else "linear"


def growth_class(exponent: float, low: float, high: float, tolerance: float = 0.1) -> str:
    """constant, linear, quadratic (the interval, widened by tolerance, holds 0, 1 or 2) or n^k."""
    for k, name in ((1.0, "linear"), (2.0, "quadratic"), (0.0, "constant"), (3.0, "cubic")):
        if low - tolerance <= k <= high + tolerance:
            return name
    return f"n^{exponent:.2f}"


def _lstsq(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Slope, intercept and R² of y on x."""
    slope, intercept = np.polyfit(x, y, 1)
    fitted = intercept + slope * x
    ss_res = float(np.sum((y - fitted) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return float(slope), float(intercept), r2


def _clusters(groups: np.ndarray | None, size: int) -> list[np.ndarray]:
    """Row indices per replication (seed); every row its own cluster without groups."""
    if groups is None:
        return [np.array([i]) for i in range(size)]
    return [np.flatnonzero(groups == g) for g in np.unique(groups)]


def _bootstrap(
    x: np.ndarray, y: np.ndarray, groups: np.ndarray | None, fit, rng: np.random.Generator
) -> np.ndarray:
    """Refits on seeds drawn with replacement (whole replications, all sizes together)."""
    clusters = _clusters(groups, len(x))
    out = []
    for _ in range(BOOTSTRAP):
        pick = rng.integers(len(clusters), size=len(clusters))
        rows = np.concatenate([clusters[i] for i in pick])
        if np.unique(x[rows]).size < 2:
            continue
        out.append(fit(x[rows], y[rows]))
    return np.array(out)


def _interval(samples: np.ndarray, column: int) -> tuple[float, float]:
    tail = (1.0 - LEVEL) / 2.0 * 100.0
    low, high = np.percentile(samples[:, column], [tail, 100.0 - tail])
    return float(low), float(high)


def power_law(n, y, groups=None, seed: int = 0) -> PowerFit:
    """Fit y ≈ a · n^k on the points with n, y > 0; k's interval from a bootstrap over seeds."""
    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    keep = (n > 0) & (y > 0) & np.isfinite(y)
    groups = None if groups is None else np.asarray(groups)[keep]
    x, ly = np.log(n[keep]), np.log(y[keep])
    if np.unique(x).size < 2:
        raise ValueError("a power-law fit needs points at two or more sizes n with y > 0")
    slope, intercept, r2 = _lstsq(x, ly)
    samples = _bootstrap(x, ly, groups, lambda a, b: _lstsq(a, b)[:2], np.random.default_rng(seed))
    low, high = _interval(samples, 0)
    return PowerFit(slope, float(np.exp(intercept)), low, high, r2, int(keep.sum()))


def straight_line(x, y, groups=None, seed: int = 0) -> LinearFit:
    """Fit y ≈ b + a · x; intervals from a bootstrap over seeds."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if np.unique(x).size < 2:
        raise ValueError("a line needs points at two or more x values")
    groups = None if groups is None else np.asarray(groups)
    slope, intercept, r2 = _lstsq(x, y)
    samples = _bootstrap(x, y, groups, lambda a, b: _lstsq(a, b)[:2], np.random.default_rng(seed))
    s_low, s_high = _interval(samples, 0)
    i_low, i_high = _interval(samples, 1)
    return LinearFit(slope, intercept, s_low, s_high, i_low, i_high, r2, len(x))


def linear_or_quadratic(n, y) -> ModelChoice:
    """Compare y = a + b n with y = a + b n + c n² by AIC (Gaussian errors)."""
    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    if np.unique(n).size < 3:
        raise ValueError("comparing linear and quadratic growth needs three or more sizes")
    scale = n.max()
    aics = []
    coefficient = 0.0
    for degree in (1, 2):
        coef = np.polyfit(n / scale, y, degree)
        rss = float(np.sum((y - np.polyval(coef, n / scale)) ** 2))
        rss = max(rss, 1e-12 * max(float(np.sum(y**2)), 1.0))
        aics.append(len(n) * np.log(rss / len(n)) + 2 * (degree + 1))
        if degree == 2:
            coefficient = float(coef[0] / scale**2)
    return ModelChoice(float(aics[0]), float(aics[1]), coefficient)
