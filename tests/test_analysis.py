"""The analysis: fits recover known exponents, one rule names every growth, the report is
computed from the data and its verdict agrees with its own tables."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import analysis.plots
import analysis.report
from analysis import balance, growth
from analysis.fits import OVER_N, SEEDS, compare_laws, power_law, straight_line
from analysis.load import Results, load
from analysis.rule import at_most_linear, classify, fastest
from analysis.tables import compute
from analysis.verdict import THESIS_CLAIMS, verdict
from batch import parse_sweep, run_sweep
from model import FormationModel

ROOT = Path(__file__).resolve().parents[1]
THESIS = ROOT.parent / "shared" / "thesis" / "self-organization-formation-2008.txt"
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
    assert fit.interval == SEEDS


def test_the_interval_narrows_with_less_noise():
    wide = power_law(*synthetic(1.0, noise=0.3))
    narrow = power_law(*synthetic(1.0, noise=0.03))
    assert narrow.high - narrow.low < (wide.high - wide.low) / 5


def test_one_replication_gets_the_regressions_interval_over_n_not_a_bootstrap():
    n, y, _ = synthetic(1.0, noise=0.05, seeds=1)
    fit = power_law(n, y, np.zeros(n.size))
    assert fit.interval == OVER_N
    assert fit.low < 1.0 < fit.high
    exact = power_law([64, 128, 256, 512], [1, 1, 1, 1], [0, 0, 0, 0])
    assert (exact.exponent, exact.low, exact.high) == (0.0, 0.0, 0.0)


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


def test_straight_line_recovers_slope_and_intercept():
    rng = np.random.default_rng(1)
    x = np.repeat(np.arange(1, 200), 20)
    groups = np.tile(np.arange(20), 199)
    y = 2.0 + 1.0 * x + rng.normal(0, 0.5, x.size)
    for fit in (straight_line(x, y, groups), straight_line(x, y)):
        assert fit.slope == pytest.approx(1.0, abs=0.002)
        assert fit.intercept == pytest.approx(2.0, abs=0.1)
        assert fit.slope_low < fit.slope < fit.slope_high
        assert fit.r2 > 0.99


def test_fits_refuse_a_single_size():
    with pytest.raises(ValueError, match="two or more sizes"):
        power_law([8, 8, 8], [1, 2, 3])


@pytest.mark.parametrize(
    ("k", "name"),
    [
        (-0.5, "decreasing"),
        (0.05, "constant"),
        (0.5, "sub-linear"),
        (0.81, "sub-linear"),
        (0.95, "linear"),
        (1.1, "linear"),
        (1.5, "super-linear"),
        (1.87, "super-linear"),
        (1.96, "quadratic"),
        (2.5, "faster than quadratic"),
    ],
)
def test_one_rule_names_every_exponent(k, name):
    assert classify(k) == name


def test_sub_linear_growth_satisfies_at_most_linear():
    # the notebook's small sweep once listed n^0.81 under "Not linear"
    assert at_most_linear(classify(0.81))
    assert at_most_linear(classify(0.0)) and at_most_linear(classify(1.05))
    assert not at_most_linear(classify(1.5)) and not at_most_linear(classify(1.96))


@pytest.mark.parametrize("k", [0.0, 0.3, 0.97, 1.2, 1.96])
def test_the_law_comparison_picks_the_law_nearest_the_exponent(k):
    n, y, _ = synthetic(k, noise=0.02)
    assert compare_laws(n, y).nearest == min((0, 1, 2), key=lambda j: abs(j - k))


SWEEP = """
seeds = 3
[parameters]
n_agents = [3, 4, 5, 8, 16, 32, 64]
formation = ["wedge", "column"]
arrival = ["random", "leader", "alternate_ends"]
sequential = true
arrival_interval = 1.0
"""


@pytest.fixture(scope="module")
def results_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    run_sweep(parse_sweep(SWEEP), folder, workers=2, progress=False)
    return folder


@pytest.fixture(scope="module")
def written(results_folder, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    proc = subprocess.run(
        [sys.executable, "-m", "analysis", "report", str(results_folder), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return out


def test_the_report_command_writes_figures_and_a_verdict(written):
    text = (written / "report.md").read_text()
    assert "## Verdict" in text
    assert (written / "report.html").read_text().startswith("<!doctype html>")
    for stem in ("growth_messages_total", "balance", "per_join", "windows"):
        assert (written / f"{stem}.png").stat().st_size > 1000
        assert (written / f"{stem}.svg").exists()
        assert f"({stem}.png)" in text
    for name in ("figure_4_1.png", "switches.png", "run.gif"):
        assert (written / "thesis" / name).exists() and f"(thesis/{name})" in text
    assert not [p for p in written.iterdir() if p.name.startswith(".report-")]
    # the sentence about one join quotes the fitted slope, which is 1 message per member
    assert "One join into a formation of m members costs 1.0" in text


def test_the_reports_verdict_is_the_one_the_tables_give(results_folder, written):
    text = (written / "report.md").read_text()
    found = verdict(compute(load(results_folder)))
    for line in found.lines():
        assert line in text
    for claim, _ in THESIS_CLAIMS:
        assert f"“{claim}”" in text


def test_every_table_names_each_growth_as_the_verdict_does(results_folder):
    tables = compute(load(results_folder))
    found = verdict(tables)
    summary = tables.summary.set_index("quantity")
    laws = tables.laws.set_index("quantity")
    fits = tables.fits
    for column, title, _ in growth.QUANTITIES:
        part = fits[fits["quantity"] == column]
        worst = fastest(part["growth"])
        assert summary.loc[title, "growth (worst case)"] == worst
        highest = part.loc[part["exponent"].idxmax()]
        assert laws.loc[title, "growth (the rule)"] == highest["growth"]
        finding = next(f for f in found.findings if f.startswith(title.capitalize()))
        assert f"{worst}, so the claim" in finding
        assert (title in found.holds) == at_most_linear(worst)
    by_fit = fits["growth from"] == "fit"
    assert (fits.loc[by_fit, "growth"] == fits.loc[by_fit, "exponent"].map(classify)).all()
    exact = fits[~by_fit]
    assert set(exact["quantity"]) == set(balance.COUNTS)
    assert set(exact["arrival"]) == {"leader", "alternate_ends"}
    named = exact["arrival"].map({"leader": "linear", "alternate_ends": "constant"})
    assert (exact["growth"] == named).all()


def test_a_closed_form_names_the_growth_where_a_fit_over_few_sizes_would_not(results_folder):
    # n = 5 ... 64 one-sided: floor((n-1)/2) fits as a power above 1.1, "super-linear"
    tables = compute(load(results_folder))
    fits = tables.fits
    row = fits[(fits["quantity"] == "balance_maneuvers") & (fits["arrival"] == "leader")].iloc[0]
    assert classify(row["exponent"]) == "super-linear"
    assert (row["growth"], row["growth from"]) == ("linear", "closed form")
    assert "balance maneuvers" in verdict(tables).holds


def test_the_thesis_sentences_are_quoted_verbatim():
    if not THESIS.exists():
        pytest.skip("the thesis text is not beside this checkout")
    text = " ".join(THESIS.read_text(encoding="utf-8").split())
    for claim, _ in THESIS_CLAIMS:
        assert claim in text


def test_identical_replications_are_found_in_the_data_and_counted_once(results_folder):
    results = load(results_folder)
    assert growth.deterministic_policies(results) == ["leader", "alternate_ends"]
    collapsed = growth.collapse(results)
    per_n = collapsed.runs.groupby(["formation", "arrival", "n_agents"]).size()
    assert (per_n.xs("random", level="arrival") == 3).all()
    assert (per_n.xs("leader", level="arrival") == 1).all()
    assert set(collapsed.joins["run_key"]) <= set(collapsed.runs["run_key"])
    fits = compute(results).fits
    assert set(fits.loc[fits["arrival"] == "leader", "interval"]) <= {OVER_N, "none"}
    assert set(fits.loc[fits["arrival"] == "random", "interval"]) == {SEEDS}


def test_the_exponent_is_shown_for_each_window(results_folder):
    fits = compute(load(results_folder)).fits
    assert growth.window_columns(fits) == ["k(n>=5)", "k(n>=8)", "k(n>=16)", "k(n>=32)"]


@pytest.mark.parametrize("formation", ["wedge", "line", "column"])
@pytest.mark.parametrize("arrival", ["leader", "left_end", "right_end", "alternate_ends"])
def test_balance_closed_forms_match_runs_of_the_model(formation, arrival):
    for n in range(2, 15):
        model = FormationModel(
            n_agents=n, formation=formation, arrival=arrival, sequential=True, rng=n
        )
        model.run_to_rest()
        assert model.balance_maneuvers == balance.closed_form(formation, arrival, n), n
        assert model.leader_reassignments == model.balance_maneuvers


def test_the_report_checks_the_closed_forms_against_every_run(results_folder):
    checks = balance.check_closed_forms(load(results_folder))
    assert checks["all match"].all()
    assert set(checks["arrival"]) == {"leader", "alternate_ends", "random"}  # random: columns
    assert set(checks.loc[checks["arrival"] == "random", "formation"]) == {"column"}
    assert (checks["balance_maneuvers matching"] == "21 of 21").all()


def _results(law: float) -> Results:
    """Synthetic runs whose costs all grow as n^law, one seed, one policy."""
    n = np.array([8, 16, 32, 64, 128, 256])
    rows = {
        "run_key": [f"k{i}" for i in range(n.size)],
        "formation": "wedge",
        "arrival": "leader",
        "n_agents": n,
        "seed": 0,
        "violations": "",
        "sequential": True,
        "joins_left": 0,
        "joins_right": 0,
        "shape_error_max": 0.0,
    }
    for column, _, _ in growth.QUANTITIES:
        rows[column] = 2.0 * n.astype(float) ** law
    runs = pd.DataFrame(rows)
    runs["messages_per_agent"] = runs["messages_total"] / runs["n_agents"]
    return Results(runs, pd.DataFrame(columns=["run_key"]), pd.DataFrame())


def test_the_verdict_follows_the_fits_not_a_fixed_text():
    linear = verdict(compute(_results(1.0)))
    assert linear.conclusion == "So the claim of linear complexity holds for every cost measured."
    assert linear.fails == []
    quadratic = verdict(compute(_results(2.0)))
    assert "busiest agent's load" in quadratic.fails and "messages per agent" in quadratic.holds
    findings = " ".join(quadratic.findings)
    assert re.search(r"Time to rest: n\^2\.00 .*quadratic, so the claim does not hold", findings)
    sub = verdict(compute(_results(0.8)))
    assert "time to rest" in sub.holds and "sub-linear, so the claim holds" in " ".join(
        sub.findings
    )


def test_report_of_a_folder_that_is_not_results_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "X"
    proc = subprocess.run(
        [sys.executable, "-m", "analysis", "report", "NOT_A_RESULTS_FOLDER", "--out", str(out)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "'NOT_A_RESULTS_FOLDER' is not a results folder" in lines[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_a_report_that_fails_half_way_leaves_the_earlier_report_as_it_was(
    results_folder, written, tmp_path, monkeypatch
):
    out = tmp_path / "report"
    shutil.copytree(written, out)
    for path in out.rglob("*"):
        if path.is_file():  # an earlier report: any file rewritten would show
            path.write_bytes(b"earlier " + path.name.encode())
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    save = analysis.plots.save
    calls = []

    def full_after_one(fig, folder, stem):
        calls.append(stem)
        if len(calls) > 1:
            raise OSError("disk full")
        return save(fig, folder, stem)

    monkeypatch.setattr(analysis.plots, "save", full_after_one)
    with pytest.raises(OSError, match="disk full"):
        analysis.report.write_report(results_folder, out)
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert calls == ["windows", "balance"]  # one figure was written, then the disk filled
    assert after == before
    calls.clear()
    with pytest.raises(OSError, match="disk full"):
        analysis.report.write_report(results_folder, tmp_path / "new" / "report")
    assert not (tmp_path / "new").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_loading_adds_per_agent_messages_and_run_parameters_to_joins(results_folder):
    results = load(results_folder)
    assert (
        (results.runs["messages_per_agent"] * results.runs["n_agents"])
        .round(6)
        .equals(results.runs["messages_total"].astype(float).round(6))
    )
    assert {"formation", "arrival", "seed"} <= set(results.joins.columns)
    assert results.policies == ["random", "leader", "alternate_ends"]
