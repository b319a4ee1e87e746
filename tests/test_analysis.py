"""The analysis: fits recover known exponents, the report is computed from the data."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.fits import growth_class, linear_or_quadratic, power_law, straight_line
from analysis.load import load
from analysis.report import verdict, write_report
from batch import parse_sweep, run_sweep

SIZES = np.array([8, 16, 32, 64, 128, 256, 512, 1024])


def synthetic(k: float, noise: float, seeds: int = 10, prefactor: float = 3.0):
    """y = a n^k times log-normal noise, one point per size and seed."""
    rng = np.random.default_rng(42)
    n = np.repeat(SIZES, seeds)
    groups = np.tile(np.arange(seeds), len(SIZES))
    y = prefactor * n**k * np.exp(rng.normal(0.0, noise, n.size))
    return n, y, groups


@pytest.mark.parametrize("k", [0.0, 0.5, 1.0, 1.5, 2.0])
def test_power_law_recovers_a_known_exponent_and_covers_it(k):
    n, y, groups = synthetic(k, noise=0.1)
    fit = power_law(n, y, groups)
    assert abs(fit.exponent - k) < 0.03
    assert fit.low <= k <= fit.high
    assert fit.low < fit.exponent < fit.high
    assert fit.prefactor == pytest.approx(3.0, rel=0.15)


def test_the_interval_narrows_with_less_noise():
    wide = power_law(*synthetic(1.0, noise=0.3))
    narrow = power_law(*synthetic(1.0, noise=0.03))
    assert narrow.high - narrow.low < (wide.high - wide.low) / 5


def test_growth_classes():
    assert power_law(*synthetic(1.0, noise=0.05)).growth == "linear"
    assert power_law(*synthetic(2.0, noise=0.05)).growth == "quadratic"
    assert power_law(*synthetic(0.0, noise=0.05)).growth == "constant"
    assert growth_class(1.5, 1.45, 1.55) == "n^1.50"


def test_straight_line_recovers_slope_and_intercept():
    rng = np.random.default_rng(1)
    x = np.repeat(np.arange(1, 200), 20)
    groups = np.tile(np.arange(20), 199)
    y = 2.0 + 1.0 * x + rng.normal(0, 0.5, x.size)
    fit = straight_line(x, y, groups)
    assert fit.slope == pytest.approx(1.0, abs=0.002)
    assert fit.intercept == pytest.approx(2.0, abs=0.1)
    assert fit.slope_low < fit.slope < fit.slope_high
    assert fit.r2 > 0.99


def test_the_95_percent_intervals_cover_the_true_exponent_most_of_the_time():
    covered = 0
    trials = 40
    for trial in range(trials):
        rng = np.random.default_rng(trial)
        n = np.repeat(SIZES, 10)
        groups = np.tile(np.arange(10), len(SIZES))
        y = 2.0 * n**1.5 * np.exp(rng.normal(0.0, 0.2, n.size))
        fit = power_law(n, y, groups, seed=trial)
        covered += fit.low <= 1.5 <= fit.high
    assert covered >= 0.85 * trials


def test_linear_or_quadratic_tells_them_apart():
    n = SIZES.astype(float)
    rng = np.random.default_rng(3)
    assert linear_or_quadratic(n, 0.5 * n**2 + 3 * n + rng.normal(0, 1, n.size)).better == (
        "quadratic"
    )
    assert linear_or_quadratic(n, 5 * n + 2 + rng.normal(0, 1, n.size)).better == "linear"


def test_fits_refuse_a_single_size():
    with pytest.raises(ValueError, match="two or more sizes"):
        power_law([8, 8, 8], [1, 2, 3])


SWEEP = """
seeds = 3
[parameters]
n_agents = [4, 8, 16, 32, 64]
formation = ["wedge", "column"]
arrival = ["random", "leader"]
sequential = true
arrival_interval = 1.0
"""


@pytest.fixture(scope="module")
def results_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    run_sweep(parse_sweep(SWEEP), folder, workers=2, progress=False)
    return folder


def test_report_is_written_with_figures_and_a_verdict_from_the_data(results_folder, tmp_path):
    path = write_report(results_folder, tmp_path)
    text = path.read_text()
    assert "## Verdict" in text
    assert (tmp_path / "report.html").read_text().startswith("<!doctype html>")
    for stem in ("growth_messages_total", "growth_balance_maneuvers", "per_join"):
        assert (tmp_path / f"{stem}.png").stat().st_size > 1000
        assert (tmp_path / f"{stem}.svg").exists()
        assert f"({stem}.png)" in text
    for name in ("figure_4_1.png", "switches.png", "run.gif"):
        assert (tmp_path / "thesis" / name).exists() and f"(thesis/{name})" in text
    # the sentence about one join quotes the fitted slope, which is 1 message per member
    assert "One join into a formation of m members costs 1.0" in text


def test_the_verdict_follows_the_fits_not_a_fixed_text():
    import pandas as pd

    def fits(exponent: float, growth: str) -> pd.DataFrame:
        return pd.DataFrame(
            [
                {
                    "quantity": q,
                    "formation": "all",
                    "arrival": "all",
                    "exponent": exponent,
                    "low": exponent - 0.01,
                    "high": exponent + 0.01,
                    "growth": growth,
                }
                for q in ("messages_total", "messages_per_agent")
            ]
        )

    empty = pd.DataFrame(columns=["formation"])
    linear = " ".join(verdict(fits(1.0, "linear"), empty))
    quadratic = " ".join(verdict(fits(2.0, "quadratic"), empty))
    assert "holds for every quantity" in linear
    assert "holds for none" in quadratic and "n^2.00" in quadratic


def test_loading_adds_per_agent_messages_and_run_parameters_to_joins(results_folder):
    results = load(results_folder)
    assert (
        (results.runs["messages_per_agent"] * results.runs["n_agents"])
        .round(6)
        .equals(results.runs["messages_total"].astype(float).round(6))
    )
    assert {"formation", "arrival", "seed"} <= set(results.joins.columns)
    assert results.policies == ["random", "leader"]
