"""Growth fits: power laws on log-log axes and straight lines, with the interval each data set
supports (a bootstrap over replications, or the regression's own interval over n)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from analysis.rule import classify

BOOTSTRAP = 500
LEVEL = 0.95
#: What an interval is over: redrawn replications, the regression's scatter over n, or nothing.
SEEDS, OVER_N, NONE = "bootstrap over seeds", "regression over n", "none"


@dataclass(frozen=True)
class PowerFit:
    """y ≈ prefactor · n^exponent, fitted by least squares on log-log axes."""

    exponent: float
    prefactor: float
    low: float  # the exponent's 95% interval, of the kind `interval` names
    high: float
    r2: float
    points: int
    interval: str = OVER_N

    @property
    def growth(self) -> str:
        """The growth class of the exponent under the report's one rule."""
        return classify(self.exponent)

    def describe(self) -> str:
        """'n^1.99 [1.98, 2.00]'."""
        if np.isnan(self.low):
            return f"n^{self.exponent:.2f}"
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
class LawChoice:
    """The laws y = a·n^j (j = 0, 1, 2) compared by Akaike's criterion on log-log axes."""

    aic: dict[int, float]

    @property
    def nearest(self) -> int:
        """The exponent j of the law with the lowest AIC."""
        return min(self.aic, key=self.aic.get)

    def delta(self, j: int) -> float:
        """AIC of a·n^j minus the lowest AIC (0 for the law chosen)."""
        return self.aic[j] - self.aic[self.nearest]


def _lstsq(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Slope, intercept and R² of y on x."""
    slope, intercept = np.polyfit(x, y, 1)
    fitted = intercept + slope * x
    ss_res = float(np.sum((y - fitted) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return float(slope), float(intercept), r2


def _clusters(groups: np.ndarray, size: int) -> list[np.ndarray]:
    """Row indices per replication (seed)."""
    return [np.flatnonzero(groups == g) for g in np.unique(groups)]


def _bootstrap(
    x: np.ndarray, y: np.ndarray, groups: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Slope and intercept of y on x refitted on replications drawn with replacement (whole
    replications, all sizes together): one row per draw, from each replication's sums."""
    clusters = _clusters(groups, len(x))
    sums = np.array(
        [[len(c), x[c].sum(), y[c].sum(), (x[c] ** 2).sum(), (x[c] * y[c]).sum()] for c in clusters]
    )
    pick = rng.integers(len(clusters), size=(BOOTSTRAP, len(clusters)))
    counts = np.zeros((BOOTSTRAP, len(clusters)))
    np.add.at(counts, (np.arange(BOOTSTRAP)[:, None], pick), 1.0)
    n, sx, sy, sxx, sxy = (counts @ sums).T
    spread = sxx - sx * sx / n
    ok = spread > 1e-12 * np.maximum(sxx, 1.0)  # a draw of one size only fits no line
    slope = (sxy[ok] - sx[ok] * sy[ok] / n[ok]) / spread[ok]
    intercept = (sy[ok] - slope * sx[ok]) / n[ok]
    return np.column_stack([slope, intercept])


def _interval(samples: np.ndarray, column: int) -> tuple[float, float]:
    tail = (1.0 - LEVEL) / 2.0 * 100.0
    low, high = np.percentile(samples[:, column], [tail, 100.0 - tail])
    return float(low), float(high)


def _regression(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Half-widths of the slope's and the intercept's intervals from the scatter of the points
    about the line (Student's t, n - 2 degrees of freedom); NaN with two points."""
    if x.size < 3:
        return float("nan"), float("nan")
    if np.ptp(y) == 0:
        return 0.0, 0.0
    fit = stats.linregress(x, y)
    t = float(stats.t.ppf(0.5 + LEVEL / 2.0, x.size - 2))
    return t * float(fit.stderr), t * float(fit.intercept_stderr)


def power_law(n, y, groups=None, seed: int = 0, interval: bool = True) -> PowerFit:
    """Fit y ≈ a · n^k on the points with n, y > 0.

    With two or more replications (groups), k's interval is a bootstrap over them; with one,
    it is the regression's interval over n (what the scatter about the line allows). Without
    `interval` only the exponent is fitted (the interval is NaN).
    """
    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    keep = (n > 0) & (y > 0) & np.isfinite(y)
    groups = None if groups is None else np.asarray(groups)[keep]
    x, ly = np.log(n[keep]), np.log(y[keep])
    if np.unique(x).size < 2:
        raise ValueError("a power-law fit needs points at two or more sizes n with y > 0")
    slope, intercept, r2 = _lstsq(x, ly)
    low = high = float("nan")
    kind = NONE
    if interval and groups is not None and np.unique(groups).size >= 2:
        samples = _bootstrap(x, ly, groups, np.random.default_rng(seed))
        low, high = _interval(samples, 0)
        kind = SEEDS
    elif interval:
        half, _ = _regression(x, ly)
        low, high = slope - half, slope + half
        kind = NONE if np.isnan(half) else OVER_N
    return PowerFit(slope, float(np.exp(intercept)), low, high, r2, int(keep.sum()), kind)


def straight_line(x, y, groups=None, seed: int = 0) -> LinearFit:
    """Fit y ≈ b + a · x; intervals from a bootstrap over two or more replications (groups),
    else the regression's own."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if np.unique(x).size < 2:
        raise ValueError("a line needs points at two or more x values")
    slope, intercept, r2 = _lstsq(x, y)
    if groups is not None and np.unique(groups).size >= 2:
        samples = _bootstrap(x, y, np.asarray(groups), np.random.default_rng(seed))
        s_low, s_high = _interval(samples, 0)
        i_low, i_high = _interval(samples, 1)
    else:
        s_half, i_half = _regression(x, y)
        s_low, s_high = slope - s_half, slope + s_half
        i_low, i_high = intercept - i_half, intercept + i_half
    return LinearFit(slope, intercept, s_low, s_high, i_low, i_high, r2, len(x))


def compare_laws(n, y, exponents: tuple[int, ...] = (0, 1, 2)) -> LawChoice:
    """Akaike's criterion of y = a·n^j for each j, fitted to log y (Gaussian errors on logs).

    On log axes a fixed law leaves the free fit's residuals plus (k - j)² Σ(log n - mean)², so
    the law chosen is always the one whose exponent is nearest the fitted k.
    """
    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    keep = (n > 0) & (y > 0) & np.isfinite(y)
    x, ly = np.log(n[keep]), np.log(y[keep])
    if np.unique(x).size < 2:
        raise ValueError("comparing growth laws needs points at two or more sizes n with y > 0")
    floor = 1e-12 * max(float(np.sum(ly**2)), 1.0)
    aic = {}
    for j in exponents:
        residual = ly - j * x
        rss = max(float(np.sum((residual - residual.mean()) ** 2)), floor)
        aic[j] = float(x.size * np.log(rss / x.size) + 2 * 1)
    return LawChoice(aic)
